#include "io/export_common.h"

#include <cmath>

#include "core/error.h"

namespace texture {

const Image* export_texture(const Mesh& mesh, const Image* texture) {
  if (texture && !texture->empty()) return texture;
  for (const auto& m : mesh.materials)
    if (!m.diffuse_texture.empty()) return &m.diffuse_texture;
  return nullptr;
}

void check_exportable(const std::string& path, const Mesh& mesh, const Image* texture) {
  if (mesh.positions.empty() || mesh.faces.empty()) fail_file(path, "cannot export a mesh without faces");
  const int n = static_cast<int>(mesh.positions.size());
  for (const auto& p : mesh.positions)
    if (!p.allFinite()) fail_file(path, "cannot export a mesh with NaN or infinite positions");
  for (const auto& f : mesh.faces)
    for (int k = 0; k < 3; ++k)
      if (f[k] < 0 || f[k] >= n) fail_file(path, "cannot export: face index out of range");
  if (mesh.has_uvs()) {
    const int nu = static_cast<int>(mesh.uvs.size());
    for (const auto& f : mesh.uv_faces)
      for (int k = 0; k < 3; ++k)
        if (f[k] < 0 || f[k] >= nu) fail_file(path, "cannot export: UV index out of range");
    for (const auto& uv : mesh.uvs)
      if (!uv.allFinite()) fail_file(path, "cannot export a mesh with NaN UVs");
  }
  if (texture && !texture->empty()) {
    if (texture->channels < 1 || texture->channels > 4 ||
        texture->data.size() != static_cast<size_t>(texture->width) * texture->height * texture->channels)
      fail_file(path, "cannot export: malformed texture image");
    if (!mesh.has_uvs()) fail_file(path, "cannot export a texture for a mesh without UVs");
  }
}

}  // namespace texture
