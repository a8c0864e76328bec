// OBJ export: OBJ + MTL (+ PNG texture). For out.obj this writes out.obj, out.mtl and, when a
// texture is given, out_texture.png (referenced by map_Kd). The material is opaque (no `Tr 1` /
// `d 0`, which some viewers read as fully transparent). All files are written atomically.
#pragma once

#include <string>

#include "geometry/mesh.h"
#include "image/image.h"

namespace texture {

// `texture` may be null: then the mesh's own first material texture is used, if any.
void save_obj(const std::string& obj_path, const Mesh& mesh, const Image* texture);

// The sibling file names save_obj writes for `obj_path`.
std::string obj_mtl_path(const std::string& obj_path);
std::string obj_texture_path(const std::string& obj_path);

}  // namespace texture
