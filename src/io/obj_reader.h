// OBJ read in one pass: parsed and checked together (the checks and messages of prevalidate_obj),
// welded without per-face allocations. Assimp's OBJ importer costs ~10 s at a million faces and
// zero-fills a 16 MB buffer even for one triangle (most of `texture info`'s start-up), so the files
// the common tools write are read here; whatever this reader does not reproduce exactly as assimp
// would (polygons of more than four corners, lines and points, corners mixing forms, line
// continuations, MTL texture options, ...) is left to assimp.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "io/polygon_soup.h"

namespace texture {

struct ObjMaterial {
  std::string name;
  std::array<float, 3> diffuse{0.6f, 0.6f, 0.6f};  // assimp's default for a material without Kd
  std::string texture;                             // map_Kd as written, empty when none
};

struct ObjContents {
  PolygonSoup soup;  // polygon_material indexes `materials`
  // As assimp lists them: its "DefaultMaterial" first (faces before any usemtl), then the MTL
  // file's materials in the order they are defined.
  std::vector<ObjMaterial> materials;
};

// std::nullopt: the file uses something only assimp reads (see above), and nothing was thrown for
// it. Otherwise every problem prevalidate_obj reports is thrown with the same message.
std::optional<ObjContents> read_obj(const std::string& path, std::string_view text);

}  // namespace texture
