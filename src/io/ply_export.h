// PLY export: binary little-endian, positions, normals and -- when the mesh has them -- per-vertex
// colours as `uchar red / green / blue` (the names MeshLab, Blender, Open3D and assimp read as
// vertex colours), one `vertex_indices` list per triangle. Written atomically. The vertex-colour
// output of `texture paint --colors vertex`. Written by hand rather than through assimp's
// exporter, which names colour properties r / g / b / a (floats) that most viewers do not read
// as colours.
#pragma once

#include <string>

#include "geometry/mesh.h"

namespace texture {

void save_ply(const std::string& path, const Mesh& mesh);

}  // namespace texture
