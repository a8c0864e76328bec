// Writes the mesh loader's seed corpus into DIR: a small valid file per format (a textured
// cube for OBJ / GLB written by our exporters), each prefixed with its format byte.
#include <cstdio>
#include <cstring>
#include <iterator>
#include <filesystem>
#include <fstream>
#include <string>

#include "fuzz/mesh_format.h"
#include "io/glb_export.h"
#include "io/mesh_io.h"
#include "io/obj_export.h"

namespace fs = std::filesystem;

namespace {

const char* kOff = "OFF\n# cube\n8 6 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n"
                   "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 2 3 7 6\n4 1 2 6 5\n4 0 4 7 3\n";
const char* kObj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
                   "f 1/1/1 2/2/1 3/3/1 4/4/1\nf -4/-4 -2/-2 -1/-1\n";
const char* kPly = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                   "element face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n"
                   "3 0 1 2\n3 0 2 3\n";
// Files from elsewhere the checks accept: an old Blender PLY header, glTF 1.0, Draco (issue 15).
const char* kPlyBlender = "ply\nformat ascii 1.0\nCreated by Blender 2.49\nelement vertex 3\nproperty float x\n"
                          "property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                          "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
const char* kGltf1 = R"({"asset":{"version":"1.0"},"buffers":{"b":{"byteLength":60,"uri":"data:application/octet-stream;base64,)"
                     R"(AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAACAPwAAgD8AAAAAAAAAAAAAgD8AAAAAAAABAAIAAAACAAMA"}},)"
                     R"("bufferViews":{"p":{"buffer":"b","byteLength":48},"i":{"buffer":"b","byteOffset":48,"byteLength":12}},)"
                     R"("accessors":{"ap":{"bufferView":"p","byteStride":12,"componentType":5126,"count":4,"type":"VEC3"},)"
                     R"("ai":{"bufferView":"i","componentType":5123,"count":6,"type":"SCALAR"}},)"
                     R"("meshes":{"m":{"primitives":[{"attributes":{"POSITION":"ap"},"indices":"ai"}]}},)"
                     R"("nodes":{"n":{"meshes":["m"]}},"scenes":{"s":{"nodes":["n"]}},"scene":"s"})";
const char* kGltfDraco =
    R"({"asset":{"version":"2.0"},"extensionsRequired":["KHR_draco_mesh_compression"],)"
    R"("buffers":[{"byteLength":69,"uri":"data:application/octet-stream;base64,)"
    R"(RFJBQ08CAgEAAAACBAEAAQIAAgMBAQAJAwAAAgABAQADAwEwARADADSCiAQAAAAA/z8AAAAAAAAAAAAAAAAAAAAAgD8O"}],)"
    R"("bufferViews":[{"buffer":0,"byteLength":69}],)"
    R"("accessors":[{"componentType":5126,"count":4,"type":"VEC3"},{"componentType":5123,"count":6,"type":"SCALAR"}],)"
    R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1,)"
    R"("extensions":{"KHR_draco_mesh_compression":{"bufferView":0,"attributes":{"POSITION":0}}}}]}],)"
    R"("nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0})";
const char* kStl = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";

void seed(const fs::path& dir, const std::string& name, int format, const std::string& body) {
  std::ofstream out(dir / name, std::ios::binary);
  out.put(static_cast<char>(format));
  out << body;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_fuzz_seeds DIR\n");
    return 2;
  }
  const fs::path dir = argv[1];
  fs::create_directories(dir);
  seed(dir, "obj", 0, kObj);
  seed(dir, "off", 1, kOff);
  seed(dir, "ply", 2, kPly);
  seed(dir, "stl", 3, kStl);
  seed(dir, "ply_blender", 2, kPlyBlender);
  seed(dir, "gltf1", 5, kGltf1);
  seed(dir, "gltf_draco", 5, kGltfDraco);
  // GLB and glTF from our own writer (cube with UVs, untextured: keeps the seed small).
  const fs::path tmp = dir / "tmp";
  fs::create_directories(tmp);
  { std::ofstream(tmp / "c.off") << kOff; }
  texture::Mesh cube = texture::load_mesh((tmp / "c.off").string());
  cube.uvs = {{0, 0}, {1, 0}, {0, 1}};
  cube.uv_faces.assign(cube.faces.size(), Eigen::Vector3i(0, 1, 2));
  texture::Image tex(2, 2, 3, 0.5f);
  texture::save_glb((tmp / "c.glb").string(), cube, &tex);
  const std::string glb = slurp(tmp / "c.glb");
  seed(dir, "glb", 4, glb);
  std::uint32_t json_len = 0;
  std::memcpy(&json_len, glb.data() + 12, 4);
  seed(dir, "gltf", 5, glb.substr(20, json_len));  // JSON only: buffer refs fail cleanly
  fs::remove_all(tmp);
  std::printf("make_fuzz_seeds: wrote 9 seeds into %s\n", dir.c_str());
  return 0;
}
