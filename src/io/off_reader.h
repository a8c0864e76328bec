// OFF read in one pass: parsed and checked together (the checks and messages of prevalidate_off),
// welded without per-face allocations. Triangle-only files (CGAL's, scans) are read here; files
// with larger polygons are left to assimp, whose polygon split this reader does not reproduce.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "geometry/mesh.h"

namespace texture {

// std::nullopt: a polygon of more than three corners (nothing was thrown for the file then).
// Positions are welded by exact equality in file order (unreferenced ones kept, as assimp's OFF
// importer keeps them); colours, normals and texture coordinates of the variants are not used.
// Throws Error for every problem prevalidate_off reports, with the same message.
std::optional<Mesh> read_off(const std::string& path, std::string_view text);

}  // namespace texture
