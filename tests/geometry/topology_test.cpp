#include "geometry/topology.h"

#include <gtest/gtest.h>

namespace texture {
namespace {

Mesh make(std::vector<Eigen::Vector3f> p, std::vector<Eigen::Vector3i> f) {
  Mesh m;
  m.positions = std::move(p);
  m.faces = std::move(f);
  return m;
}

Mesh tetrahedron() {
  return make({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}});
}

TEST(Topology, ClosedTetrahedron) {
  const MeshStats s = compute_mesh_stats(tetrahedron());
  EXPECT_EQ(s.vertices, 4u);
  EXPECT_EQ(s.faces, 4u);
  EXPECT_EQ(s.edges, 6u);
  EXPECT_EQ(s.boundary_edges, 0u);
  EXPECT_EQ(s.non_manifold_edges, 0u);
  EXPECT_EQ(s.connected_components, 1u);
  EXPECT_EQ(s.degenerate_faces, 0u);
  // V - E + F = 2 for a sphere-like surface.
  EXPECT_EQ(static_cast<long>(s.vertices) - static_cast<long>(s.edges) + static_cast<long>(s.faces), 2);
  EXPECT_EQ(s.bbox_min, Eigen::Vector3f(0, 0, 0));
  EXPECT_EQ(s.bbox_max, Eigen::Vector3f(1, 1, 1));
  EXPECT_NEAR(s.surface_area, 1.5 + std::sqrt(3.0) / 2, 1e-6);
}

TEST(Topology, OpenTriangleHasThreeBoundaryEdges) {
  const MeshStats s = compute_mesh_stats(make({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}}));
  EXPECT_EQ(s.boundary_edges, 3u);
  EXPECT_EQ(s.connected_components, 1u);
}

TEST(Topology, ComponentsAndUnreferencedVertices) {
  Mesh m = tetrahedron();
  const int base = static_cast<int>(m.positions.size());
  for (const auto& p : tetrahedron().positions) m.positions.push_back(p + Eigen::Vector3f(5, 0, 0));
  for (const auto& f : tetrahedron().faces) m.faces.push_back(f + Eigen::Vector3i::Constant(base));
  m.positions.push_back({9, 9, 9});  // referenced by nothing
  const MeshStats s = compute_mesh_stats(m);
  EXPECT_EQ(s.connected_components, 2u);
  EXPECT_EQ(s.unreferenced_vertices, 1u);
}

TEST(Topology, FinEdgeIsNonManifoldAndDegenerateFacesCounted) {
  // Three triangles on the edge (0, 1), plus a zero-area and a repeated-index face.
  Mesh m = make({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {2, 0, 0}},
                {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}, {0, 1, 5}, {2, 2, 3}});
  const MeshStats s = compute_mesh_stats(m);
  EXPECT_EQ(s.non_manifold_edges, 1u);
  EXPECT_EQ(s.degenerate_faces, 2u);  // collinear (0, 1, 5) and repeated (2, 2, 3)
}

TEST(Topology, OutOfRangeFacesDoNotCrash) {
  const MeshStats s = compute_mesh_stats(make({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 7}, {0, 1, 2}}));
  EXPECT_EQ(s.degenerate_faces, 1u);
  EXPECT_EQ(s.boundary_edges, 3u);
}

}  // namespace
}  // namespace texture
