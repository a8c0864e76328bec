// Polygons as a text format lists them (OBJ, OFF: per corner a position, texture coordinate and
// normal line), turned into a Mesh the way the assimp path builds one, so that a file gives the
// same Mesh whichever reader took it: positions and UVs welded by exact equality and numbered by
// first use, quads split as assimp's Triangulate splits them, per-position normals as the mean of
// the corners' unit normals.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "geometry/mesh.h"

namespace texture {

struct PolygonSoup {
  std::vector<Eigen::Vector3f> positions;  // one per position line, unreferenced ones included
  std::vector<Eigen::Vector2f> uvs;        // one per texture-coordinate line
  std::vector<Eigen::Vector3f> normals;    // one per normal line
  // Corners of all polygons, 0-based line numbers; uv / normal are -1 when absent, and must be
  // absent on every corner or on none (the readers send mixed files to assimp).
  std::vector<std::int32_t> corner_position, corner_uv, corner_normal;
  std::vector<std::uint32_t> polygon_start;    // first corner of each polygon; 3 or 4 corners each
  std::vector<std::int32_t> polygon_material;  // per polygon; empty when the format has none
};

// Faces, UVs, normals and face_material (materials are the caller's). Throws Error naming `path`
// for a non-finite coordinate, as the assimp path does.
// Per-position normals from the sums of their corners' unit normals: the mean direction, or +Y
// where the corners cancel (both readers and the assimp path use this).
std::vector<Eigen::Vector3f> normals_from_sums(const std::vector<Eigen::Vector3f>& sums);

Mesh mesh_from_polygon_soup(const PolygonSoup& soup, const std::string& path);

}  // namespace texture
