#include "geometry/topology.h"

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <utility>

#include <Eigen/Geometry>

namespace texture {
namespace {

// Union-find with path halving; joins vertices that share a face.
struct DisjointSets {
  std::vector<int> parent;
  explicit DisjointSets(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void join(int a, int b) {
    a = find(a), b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

}  // namespace

MeshStats compute_mesh_stats(const Mesh& mesh) {
  MeshStats s;
  const size_t nv = mesh.positions.size();
  s.vertices = nv;
  s.faces = mesh.faces.size();
  s.has_uvs = mesh.has_uvs();
  s.has_normals = mesh.has_normals();
  s.materials = mesh.materials.size();
  s.has_texture = mesh.has_texture();
  if (nv > 0) {
    s.bbox_min = s.bbox_max = mesh.positions[0];
    for (const auto& p : mesh.positions) {
      s.bbox_min = s.bbox_min.cwiseMin(p);
      s.bbox_max = s.bbox_max.cwiseMax(p);
    }
  }

  // Sorting the undirected edges (rather than hashing) keeps memory flat and the counts
  // deterministic for meshes with millions of faces.
  std::vector<std::uint64_t> edges;
  edges.reserve(mesh.faces.size() * 3);
  std::vector<char> referenced(nv, 0);
  DisjointSets sets(nv);
  for (const auto& f : mesh.faces) {
    bool in_range = true;
    for (int k = 0; k < 3; ++k) in_range = in_range && f[k] >= 0 && static_cast<size_t>(f[k]) < nv;
    if (!in_range) {  // callers validate; stats stay defined on broken meshes anyway
      ++s.degenerate_faces;
      continue;
    }
    const Eigen::Vector3d a = mesh.positions[f[0]].cast<double>();
    const Eigen::Vector3d b = mesh.positions[f[1]].cast<double>();
    const Eigen::Vector3d c = mesh.positions[f[2]].cast<double>();
    const double area = 0.5 * (b - a).cross(c - a).norm();
    s.surface_area += area;
    const bool repeated = f[0] == f[1] || f[1] == f[2] || f[0] == f[2];
    if (repeated || !(area > 0.0)) ++s.degenerate_faces;
    for (int k = 0; k < 3; ++k) {
      referenced[f[k]] = 1;
      const std::uint32_t i = f[k], j = f[(k + 1) % 3];
      if (i == j) continue;
      edges.push_back((std::uint64_t(std::min(i, j)) << 32) | std::max(i, j));
    }
    sets.join(f[0], f[1]);
    sets.join(f[1], f[2]);
  }
  std::sort(edges.begin(), edges.end());
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    const size_t uses = j - i;
    ++s.edges;
    if (uses == 1) ++s.boundary_edges;
    if (uses > 2) ++s.non_manifold_edges;
    i = j;
  }
  for (size_t v = 0; v < nv; ++v) {
    if (!referenced[v]) {
      ++s.unreferenced_vertices;
      continue;
    }
    if (sets.find(static_cast<int>(v)) == static_cast<int>(v)) ++s.connected_components;
  }
  return s;
}

}  // namespace texture
