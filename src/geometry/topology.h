// Topology statistics of a triangle mesh (for `texture info` and sanity checks).
#pragma once

#include <Eigen/Core>

#include "geometry/mesh.h"

namespace texture {

struct MeshStats {
  size_t vertices = 0;
  size_t faces = 0;
  size_t degenerate_faces = 0;     // repeated index or zero area
  size_t unreferenced_vertices = 0;
  size_t edges = 0;                // unique undirected edges
  size_t boundary_edges = 0;       // used by exactly one face
  size_t non_manifold_edges = 0;   // used by three or more faces
  size_t connected_components = 0; // of faces, joined through shared vertices
  bool has_uvs = false;
  bool has_normals = false;
  size_t materials = 0;
  bool has_texture = false;
  Eigen::Vector3f bbox_min = Eigen::Vector3f::Zero();
  Eigen::Vector3f bbox_max = Eigen::Vector3f::Zero();
  double surface_area = 0.0;
};

MeshStats compute_mesh_stats(const Mesh& mesh);

}  // namespace texture
