#include "io/mesh_io.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include <Eigen/Geometry>

#include "core/error.h"
#include "geometry/topology.h"
#include "image/image_io.h"
#include "io/glb_export.h"
#include "io/io_test_files.h"
#include "io/obj_export.h"
#include "support/test_support.h"

namespace texture {
namespace {

namespace fs = std::filesystem;

std::set<std::array<float, 3>> position_set(const Mesh& m) {
  std::set<std::array<float, 3>> s;
  for (const auto& p : m.positions) s.insert({p.x(), p.y(), p.z()});
  return s;
}

std::set<std::array<float, 3>> cube_set() {
  return std::set<std::array<float, 3>>(test::cube_corners().begin(), test::cube_corners().end());
}

// Every format of the same closed cube must load to the same welded surface.
void expect_closed_cube(const Mesh& m, const std::string& what) {
  EXPECT_EQ(m.positions.size(), 8u) << what;
  EXPECT_EQ(m.faces.size(), 12u) << what;
  EXPECT_EQ(position_set(m), cube_set()) << what;
  const MeshStats s = compute_mesh_stats(m);
  EXPECT_EQ(s.boundary_edges, 0u) << what;
  EXPECT_EQ(s.non_manifold_edges, 0u) << what;
  EXPECT_EQ(s.connected_components, 1u) << what;
  EXPECT_NEAR(s.surface_area, 6.0, 1e-5) << what;
  // Outward orientation: the signed volume of a closed, outward mesh is positive.
  double volume = 0;
  for (const auto& f : m.faces)
    volume += m.positions[f[0]].cast<double>().dot(m.positions[f[1]].cast<double>().cross(m.positions[f[2]].cast<double>())) / 6;
  EXPECT_NEAR(volume, 1.0, 1e-5) << what;
}

TEST(MeshIo, EveryFormatLoadsTheSameWeldedCube) {
  const auto dir = test::temp_dir("mesh_io_formats");
  const std::vector<std::pair<std::string, std::string>> files = {
      {"cube.obj", test::cube_obj(false)},           {"cube_uv.obj", test::cube_obj(true)},
      {"cube.off", test::cube_off()},                {"cube_c.off", test::cube_off("COFF")},
      {"cube.ply", test::cube_ply_ascii()},          {"cube_le.ply", test::cube_ply_binary(false)},
      {"cube_be.ply", test::cube_ply_binary(true)},  {"cube.stl", test::cube_stl_ascii()},
      {"cube_bin.stl", test::cube_stl_binary()}};
  for (const auto& [name, bytes] : files) {
    test::write_file(dir / name, bytes);
    expect_closed_cube(load_mesh((dir / name).string()), name);
  }
}

TEST(MeshIo, ObjKeepsSeamUvsAndMaterials) {
  const auto dir = test::temp_dir("mesh_io_obj_uv");
  test::write_file(dir / "cube.obj", test::cube_obj(true, true));
  test::write_file(dir / "cube.mtl", test::cube_mtl());
  const Mesh m = load_mesh((dir / "cube.obj").string());
  expect_closed_cube(m, "uv cube");
  ASSERT_TRUE(m.has_uvs());
  EXPECT_EQ(m.uvs.size(), 24u);  // one chart per face: positions welded, UVs not
  // Each face's corners carry the UVs of its quad: u inside [f/6, (f+1)/6).
  std::set<int> charts;
  for (size_t f = 0; f < m.faces.size(); ++f) {
    const int chart = static_cast<int>(m.uvs[m.uv_faces[f][0]].x() * 6 + 1e-4);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(static_cast<int>(m.uvs[m.uv_faces[f][k]].x() * 6 + 1e-4), chart);
    charts.insert(chart);
  }
  EXPECT_EQ(charts.size(), 6u);
  ASSERT_EQ(m.face_material.size(), m.faces.size());
  std::set<std::string> used;
  for (int i : m.face_material) used.insert(m.materials.at(i).name);
  EXPECT_EQ(used, (std::set<std::string>{"red", "blue"}));
  for (size_t f = 0; f < m.faces.size(); ++f) {
    const auto& d = m.materials[m.face_material[f]].diffuse;
    EXPECT_TRUE(d[0] == 1.f || d[2] == 1.f);
  }
}

TEST(MeshIo, ObjLoadsItsTextureRelativeToTheFile) {
  const auto dir = test::temp_dir("mesh_io_obj_tex");
  fs::create_directories(dir / "maps");
  Image tex(4, 2, 3);
  for (size_t i = 0; i < tex.data.size(); ++i) tex.data[i] = static_cast<float>(i * 10 % 256) / 255.f;
  save_png((dir / "maps" / "t.png").string(), tex);
  test::write_file(dir / "cube.obj", test::cube_obj(true, true));
  test::write_file(dir / "cube.mtl", test::cube_mtl("maps/t.png"));
  const Mesh m = load_mesh((dir / "cube.obj").string());
  ASSERT_TRUE(m.has_texture());
  const Image* loaded = nullptr;
  for (const auto& mat : m.materials)
    if (!mat.diffuse_texture.empty()) loaded = &mat.diffuse_texture;
  ASSERT_NE(loaded, nullptr);
  EXPECT_EQ(loaded->width, 4);
  EXPECT_EQ(loaded->data, tex.data);

  MeshLoadOptions no_textures;
  no_textures.load_textures = false;
  EXPECT_FALSE(load_mesh((dir / "cube.obj").string(), no_textures).has_texture());

  test::write_file(dir / "cube.mtl", test::cube_mtl("maps/missing.png"));
  try {
    load_mesh((dir / "cube.obj").string());
    FAIL() << "a missing texture must be an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.png"), std::string::npos) << e.what();
  }
}

TEST(MeshIo, UpZRotatesToYUp) {
  const auto dir = test::temp_dir("mesh_io_up");
  test::write_file(dir / "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 0 2\nf 1 2 3\n");
  MeshLoadOptions z;
  z.up = "z";
  const Mesh m = load_mesh((dir / "tri.obj").string(), z);
  const MeshStats s = compute_mesh_stats(m);
  EXPECT_FLOAT_EQ(s.bbox_max.y(), 2.f);  // file +Z is our +Y
  EXPECT_FLOAT_EQ(s.bbox_max.z(), 0.f);
  z.up = "x";
  EXPECT_THROW(load_mesh((dir / "tri.obj").string(), z), Error);
}

// Corner-wise comparison (faces keep their order through both writers).
void expect_same_corners(const Mesh& a, const Mesh& b, bool uvs, const std::string& what) {
  ASSERT_EQ(a.faces.size(), b.faces.size()) << what;
  for (size_t f = 0; f < a.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      ASSERT_TRUE(a.positions[a.faces[f][k]].isApprox(b.positions[b.faces[f][k]], 1e-6f)) << what << " face " << f;
      if (uvs) ASSERT_TRUE(a.uvs[a.uv_faces[f][k]].isApprox(b.uvs[b.uv_faces[f][k]], 1e-6f)) << what << " face " << f;
    }
}

TEST(MeshIo, ObjAndGlbRoundTripGeometryUvsAndTexture) {
  const auto dir = test::temp_dir("mesh_io_roundtrip");
  const std::string example = (test::source_dir() / "examples" / "vase.obj").string();
  const Mesh vase = load_mesh(example);
  ASSERT_TRUE(vase.has_uvs());
  const MeshStats vs = compute_mesh_stats(vase);
  EXPECT_EQ(vs.connected_components, 1u);
  EXPECT_EQ(vs.boundary_edges, 0u);
  EXPECT_EQ(static_cast<long>(vs.vertices) - static_cast<long>(vs.edges) + static_cast<long>(vs.faces), 2);
  Image tex(8, 4, 3);
  for (size_t i = 0; i < tex.data.size(); ++i) tex.data[i] = static_cast<float>(i * 7 % 256) / 255.f;

  save_obj((dir / "out.obj").string(), vase, &tex);
  save_glb((dir / "out.glb").string(), vase, &tex);
  for (const char* name : {"out.obj", "out.glb"}) {
    const Mesh back = load_mesh((dir / name).string());
    expect_same_corners(vase, back, true, name);
    EXPECT_EQ(back.positions.size(), vase.positions.size()) << name;  // welded again
    ASSERT_TRUE(back.has_texture()) << name;
    const Image* t = nullptr;
    for (const auto& m : back.materials)
      if (!m.diffuse_texture.empty()) t = &m.diffuse_texture;
    EXPECT_EQ(t->data, tex.data) << name;
  }
  EXPECT_TRUE(load_mesh((dir / "out.glb").string()).has_normals());
}

TEST(MeshIo, GltfWithExternalBufferLoads) {
  const auto dir = test::temp_dir("mesh_io_gltf");
  test::write_file(dir / "cube.obj", test::cube_obj(true));
  save_glb((dir / "cube.glb").string(), load_mesh((dir / "cube.obj").string()), nullptr);
  // Unpack the GLB into .gltf + .bin.
  const std::string glb = test::read_whole(dir / "cube.glb");
  std::uint32_t json_len = 0, bin_len = 0;
  std::memcpy(&json_len, glb.data() + 12, 4);
  std::memcpy(&bin_len, glb.data() + 20 + json_len, 4);
  auto j = nlohmann::json::parse(glb.substr(20, json_len));
  j["buffers"][0]["uri"] = "cube.bin";
  test::write_file(dir / "cube.bin", glb.substr(28 + json_len, bin_len));
  test::write_file(dir / "cube.gltf", j.dump());
  expect_closed_cube(load_mesh((dir / "cube.gltf").string()), "gltf");
}

TEST(MeshIo, BadFilesAreErrorsNamingTheFile) {
  // The CLI tests cover every bad input through the binary; these run the loader itself.
  const auto dir = test::temp_dir("mesh_io_bad");
  const std::vector<std::pair<std::string, std::string>> files = {
      {"empty.obj", ""},
      {"zero_index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"},
      {"big_index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n"},
      {"neg_index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n"},
      {"nan.obj", "v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"},
      {"no_faces.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"},
      {"degenerate.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n"},
      {"absurd.off", "OFF\n1000000000 1000000000 0\n0 0 0\n"},
      {"absurd.ply", test::ply_header("binary_little_endian", 200000000, 1)},
      {"index.ply", test::cube_ply_binary(false, 99)},
      // fuzz/mesh_loader_fuzz: a row one value short, so assimp's line reader saw a 0-corner face
      // and its triangulation aborted.
      {"short_row.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                        "property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
                        "0 0 0\n1 0\n3 0 1 2\n3 0 2 3\n0 1 2\n3 0 2 3\n"},
      {"long_row.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                       "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                       "0 0 0 7\n1 0 0\n0 1 0\n3 0 1 2\n"},
      {"absurd.stl", test::cube_stl_binary().substr(0, 80) + std::string("\xff\xff\xff\x0f", 4)},
      {"garbage.glb", "glTF\x02\0\0\0garbage garbage"},
  };
  for (const auto& [name, bytes] : files) {
    test::write_file(dir / name, bytes);
    try {
      load_mesh((dir / name).string());
      ADD_FAILURE() << name << " loaded";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind((dir / name).string() + ": ", 0), 0u) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace texture
