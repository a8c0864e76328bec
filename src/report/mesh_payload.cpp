#include "report/mesh_payload.h"

#include <cstdint>
#include <map>
#include <unordered_map>
#include <utility>
#include <vector>

#include "report/embed.h"

namespace texture::report {

nlohmann::json mesh_payload(const Mesh& mesh, MeshPayloadStats* stats) {
  const bool has_uvs = mesh.has_uvs();
  std::vector<float> positions, uvs, colors;
  const bool has_colors = mesh.has_colors();
  std::vector<std::uint32_t> indices;
  std::unordered_map<std::uint64_t, std::uint32_t> corner_vertex;  // (position, uv) -> vertex
  auto vertex = [&](int p, int t) {
    const std::uint64_t key = (std::uint64_t(std::uint32_t(p)) << 32) | std::uint32_t(t);
    auto [it, inserted] = corner_vertex.emplace(key, static_cast<std::uint32_t>(positions.size() / 3));
    if (inserted) {
      for (int k = 0; k < 3; ++k) positions.push_back(mesh.positions[p][k]);
      uvs.push_back(has_uvs ? mesh.uvs[t][0] : 0.f);
      uvs.push_back(has_uvs ? mesh.uvs[t][1] : 0.f);
      if (has_colors)
        for (int k = 0; k < 3; ++k) colors.push_back(mesh.colors[p][k]);
    }
    return it->second;
  };
  // Position edge (lo, hi) -> the UV indices each face gives its two ends (and
  // that face's vertices), to find seams: an edge is a seam when a second face
  // maps it differently, or when only one face has it (the chart's border).
  struct EdgeUse {
    int count = 0;
    std::pair<int, int> uv{-1, -1};
    std::pair<std::uint32_t, std::uint32_t> verts{0, 0};
    bool seam = false;
  };
  std::map<std::pair<int, int>, EdgeUse> edges;
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& face = mesh.faces[f];
    const Eigen::Vector3i uvf = has_uvs ? mesh.uv_faces[f] : Eigen::Vector3i(0, 0, 0);
    std::uint32_t v[3];
    for (int k = 0; k < 3; ++k) {
      v[k] = vertex(face[k], uvf[k]);
      indices.push_back(v[k]);
    }
    for (int k = 0; k < 3; ++k) {
      int a = face[k], b = face[(k + 1) % 3], ta = uvf[k], tb = uvf[(k + 1) % 3];
      std::uint32_t va = v[k], vb = v[(k + 1) % 3];
      if (a > b) std::swap(a, b), std::swap(ta, tb), std::swap(va, vb);
      EdgeUse& e = edges[{a, b}];
      if (e.count++ == 0) {
        e.uv = {ta, tb};
        e.verts = {va, vb};
      } else if (e.uv != std::make_pair(ta, tb)) {
        e.seam = true;
      }
    }
  }
  std::vector<std::uint32_t> seams;
  if (has_uvs)
    for (const auto& [key, e] : edges)
      if (e.seam || e.count == 1) {
        seams.push_back(e.verts.first);
        seams.push_back(e.verts.second);
      }
  if (stats) *stats = {positions.size() / 3, indices.size() / 3, seams.size() / 2};
  nlohmann::json payload = {{"positions", base64(positions)},       {"uvs", base64(uvs)},
                            {"indices", base64(indices)},           {"seams", base64(seams)},
                            {"vertex_count", positions.size() / 3}, {"triangle_count", indices.size() / 3}};
  if (has_colors) payload["colors"] = base64(colors);  // sRGB values, as the texture's
  return payload;
}

}  // namespace texture::report
