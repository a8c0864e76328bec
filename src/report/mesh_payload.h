// A mesh as the report viewer's three.js BufferGeometry takes it: one vertex
// per distinct (position, UV) corner, little-endian Float32 positions / UVs and
// Uint32 triangle indices, base64 in JSON; plus the UV seams (edges whose two
// faces disagree on the UVs, and UV boundary edges) as Uint32 index pairs into
// the same vertices. A mesh with vertex colours adds them (Float32 RGB per vertex).
#pragma once

#include <nlohmann/json.hpp>

#include "geometry/mesh.h"

namespace texture::report {

struct MeshPayloadStats {
  std::size_t vertices = 0;
  std::size_t triangles = 0;
  std::size_t seam_edges = 0;
};

// The mesh must have UVs (uv_faces the same size as faces); a mesh without them
// gets UV (0, 0).
nlohmann::json mesh_payload(const Mesh& mesh, MeshPayloadStats* stats = nullptr);

}  // namespace texture::report
