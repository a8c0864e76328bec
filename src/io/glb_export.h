// GLB export: one binary glTF 2.0 file with positions (with min/max), normals, UVs and the
// base-colour texture embedded as PNG; every chunk and view 4-byte aligned. Written atomically.
// Output passes the Khronos glTF validator with 0 errors (scripts/validate-gltf.mjs).
#pragma once

#include <string>

#include "geometry/mesh.h"
#include "image/image.h"

namespace texture {

// `texture` may be null: then the mesh's own first material texture is used, if any.
void save_glb(const std::string& path, const Mesh& mesh, const Image* texture);

// By OUT's extension: .obj -> save_obj, .glb -> save_glb; anything else is an Error.
void save_mesh(const std::string& path, const Mesh& mesh, const Image* texture);

}  // namespace texture
