// glTF 2.0 binary writer. nlohmann::json builds the JSON chunk; the binary chunk is laid out
// by hand (positions, normals, UVs, indices, PNG), each view 4-byte aligned as glTF requires.
#include "io/glb_export.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <unordered_map>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/file_util.h"
#include "image/color_space.h"
#include "image/image_io.h"
#include "io/export_common.h"

namespace texture {
namespace {

constexpr int kFloat = 5126, kUnsignedInt = 5125;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;

class BinaryChunk {
 public:
  // Appends `size` bytes as a new bufferView; returns its index.
  int add_view(nlohmann::json& views, const void* data, size_t size, int target) {
    while (bytes_.size() % 4) bytes_.push_back(0);
    nlohmann::json view = {{"buffer", 0}, {"byteOffset", bytes_.size()}, {"byteLength", size}};
    if (target) view["target"] = target;
    const auto* p = static_cast<const std::uint8_t*>(data);
    bytes_.insert(bytes_.end(), p, p + size);
    views.push_back(view);
    return static_cast<int>(views.size()) - 1;
  }
  std::vector<std::uint8_t>& bytes() { return bytes_; }

 private:
  std::vector<std::uint8_t> bytes_;
};

void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  std::uint8_t b[4];
  std::memcpy(b, &v, 4);  // GLB is little-endian, as is every platform we build for
  out.insert(out.end(), b, b + 4);
}

}  // namespace

void save_glb(const std::string& path, const Mesh& mesh, const Image* texture) {
  const Image* tex = export_texture(mesh, texture);
  check_exportable(path, mesh, tex);
  const bool uvs = mesh.has_uvs();

  // glTF attributes are per vertex: split positions where a corner's UV differs (seams).
  std::vector<float> positions, normals, texcoords, colors;
  const bool vertex_colors = mesh.has_colors();
  std::vector<std::uint32_t> indices;
  indices.reserve(mesh.faces.size() * 3);
  std::vector<Eigen::Vector3f> vertex_normals = mesh.normals;
  if (!mesh.has_normals()) {
    Mesh copy;
    copy.positions = mesh.positions;
    copy.faces = mesh.faces;
    compute_vertex_normals(copy);
    vertex_normals = std::move(copy.normals);
  }
  std::unordered_map<std::uint64_t, std::uint32_t> corner_vertex;
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t p = static_cast<std::uint32_t>(mesh.faces[f][k]);
      const std::uint32_t t = uvs ? static_cast<std::uint32_t>(mesh.uv_faces[f][k]) : 0;
      const std::uint64_t key = (std::uint64_t(p) << 32) | t;
      auto [it, inserted] = corner_vertex.emplace(key, static_cast<std::uint32_t>(positions.size() / 3));
      if (inserted) {
        for (int c = 0; c < 3; ++c) positions.push_back(mesh.positions[p][c]);
        Eigen::Vector3f n = vertex_normals[p];
        const float len = n.norm();
        n = std::isfinite(len) && len > 0.f ? Eigen::Vector3f(n / len) : Eigen::Vector3f(0.f, 1.f, 0.f);
        for (int c = 0; c < 3; ++c) normals.push_back(n[c]);
        if (vertex_colors)
          for (int c = 0; c < 3; ++c) colors.push_back(srgb_to_linear(mesh.colors[p][c]));
        if (uvs) {
          texcoords.push_back(mesh.uvs[t].x());
          texcoords.push_back(1.f - mesh.uvs[t].y());  // glTF: origin top-left, v down
        }
      }
      indices.push_back(it->second);
    }
  }
  const size_t vertex_count = positions.size() / 3;
  std::array<float, 3> lo, hi;
  lo.fill(std::numeric_limits<float>::max());
  hi.fill(std::numeric_limits<float>::lowest());
  for (size_t v = 0; v < vertex_count; ++v)
    for (int c = 0; c < 3; ++c) {
      lo[c] = std::min(lo[c], positions[v * 3 + c]);
      hi[c] = std::max(hi[c], positions[v * 3 + c]);
    }

  nlohmann::json views = nlohmann::json::array(), accessors = nlohmann::json::array();
  BinaryChunk bin;
  auto accessor = [&](int view, size_t count, const char* type, int component) {
    accessors.push_back({{"bufferView", view}, {"componentType", component}, {"count", count}, {"type", type}});
    return static_cast<int>(accessors.size()) - 1;
  };
  nlohmann::json attributes;
  const int pos =
      accessor(bin.add_view(views, positions.data(), positions.size() * 4, kArrayBuffer), vertex_count, "VEC3", kFloat);
  // Exact float32 values (double holds them exactly), as the validator compares them.
  accessors[pos]["min"] = {double(lo[0]), double(lo[1]), double(lo[2])};
  accessors[pos]["max"] = {double(hi[0]), double(hi[1]), double(hi[2])};
  attributes["POSITION"] = pos;
  attributes["NORMAL"] =
      accessor(bin.add_view(views, normals.data(), normals.size() * 4, kArrayBuffer), vertex_count, "VEC3", kFloat);
  if (uvs)
    attributes["TEXCOORD_0"] = accessor(bin.add_view(views, texcoords.data(), texcoords.size() * 4, kArrayBuffer),
                                        vertex_count, "VEC2", kFloat);
  // COLOR_0 is linear RGB (glTF 2.0 3.7.2.1); the colours are stored as images store them (sRGB).
  if (vertex_colors)
    attributes["COLOR_0"] =
        accessor(bin.add_view(views, colors.data(), colors.size() * 4, kArrayBuffer), vertex_count, "VEC3", kFloat);
  const int idx = accessor(bin.add_view(views, indices.data(), indices.size() * 4, kElementArrayBuffer), indices.size(),
                           "SCALAR", kUnsignedInt);

  nlohmann::json material = {{"name", tex ? "textured" : "default"}};
  nlohmann::json pbr = {{"metallicFactor", 0.0}, {"roughnessFactor", 1.0}};
  nlohmann::json gltf = {{"asset", {{"version", "2.0"}, {"generator", "texture.cpp"}}}};
  if (tex) {
    const auto png = encode_png(*tex);
    const int view = bin.add_view(views, png.data(), png.size(), 0);
    gltf["images"] = {{{"bufferView", view}, {"mimeType", "image/png"}}};
    // Linear filtering, repeat wrapping: the glTF defaults, spelled out for viewers.
    gltf["samplers"] = {{{"magFilter", 9729}, {"minFilter", 9987}, {"wrapS", 10497}, {"wrapT", 10497}}};
    gltf["textures"] = {{{"sampler", 0}, {"source", 0}}};
    pbr["baseColorTexture"] = {{"index", 0}};
  } else if (vertex_colors) {
    pbr["baseColorFactor"] = {1.0, 1.0, 1.0, 1.0};  // the colours alone
  } else {
    const auto& d = mesh.materials.empty() ? std::array<float, 3>{0.8f, 0.8f, 0.8f} : mesh.materials[0].diffuse;
    auto clamp01 = [](float v) { return std::isfinite(v) ? std::min(1.0, std::max(0.0, double(v))) : 0.8; };
    pbr["baseColorFactor"] = {clamp01(d[0]), clamp01(d[1]), clamp01(d[2]), 1.0};
  }
  material["pbrMetallicRoughness"] = pbr;
  gltf["materials"] = nlohmann::json::array({material});
  using json = nlohmann::json;
  json primitive = json::object();
  primitive["attributes"] = attributes;
  primitive["indices"] = idx;
  primitive["material"] = 0;
  primitive["mode"] = 4;
  json mesh_json = json::object();
  mesh_json["primitives"] = json::array({primitive});
  gltf["meshes"] = json::array({mesh_json});
  json node = json::object();
  node["mesh"] = 0;
  gltf["nodes"] = json::array({node});
  json scene = json::object();
  scene["nodes"] = json::array({0});
  gltf["scenes"] = json::array({scene});
  gltf["scene"] = 0;
  auto& payload = bin.bytes();
  json buffer = json::object();
  buffer["byteLength"] = payload.size();
  gltf["buffers"] = json::array({buffer});
  gltf["bufferViews"] = views;
  gltf["accessors"] = accessors;

  std::string json_text = gltf.dump();
  while (json_text.size() % 4) json_text.push_back(' ');  // JSON chunk pads with spaces, BIN with zeros
  while (payload.size() % 4) payload.push_back(0);
  const size_t total = 12 + 8 + json_text.size() + 8 + payload.size();
  if (total > std::numeric_limits<std::uint32_t>::max()) fail_file(path, "mesh is too large for a GLB file (4 GiB)");
  std::vector<std::uint8_t> out;
  out.reserve(total);
  put_u32(out, 0x46546C67u);  // "glTF"
  put_u32(out, 2);
  put_u32(out, static_cast<std::uint32_t>(total));
  put_u32(out, static_cast<std::uint32_t>(json_text.size()));
  put_u32(out, 0x4E4F534Au);  // "JSON"
  out.insert(out.end(), json_text.begin(), json_text.end());
  put_u32(out, static_cast<std::uint32_t>(payload.size()));
  put_u32(out, 0x004E4942u);  // "BIN\0"
  out.insert(out.end(), payload.begin(), payload.end());
  write_file_atomically(path, out.data(), out.size());
}

}  // namespace texture
