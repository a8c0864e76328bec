// Helpers shared by the OBJ and GLB writers.
#pragma once

#include <string>

#include "geometry/mesh.h"
#include "image/image.h"

namespace texture {

// The texture an export writes: the one passed in, else the mesh's first material texture,
// else none.
const Image* export_texture(const Mesh& mesh, const Image* texture);

// Refuses meshes an exporter cannot write correctly (out-of-range indices, NaN, no faces);
// `path` names the output in the message.
void check_exportable(const std::string& path, const Mesh& mesh, const Image* texture);

}  // namespace texture
