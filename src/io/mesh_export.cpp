// save_mesh (declared in io/glb_export.h): picks the writer from the output's extension.
#include <algorithm>
#include <cctype>
#include <filesystem>

#include "core/error.h"
#include "io/glb_export.h"
#include "io/obj_export.h"
#include "io/ply_export.h"

namespace texture {

void save_mesh(const std::string& path, const Mesh& mesh, const Image* texture) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".obj") return save_obj(path, mesh, texture);
  if (ext == ".glb") return save_glb(path, mesh, texture);
  if (ext == ".ply") return save_ply(path, mesh);  // vertex colours, no texture
  fail_file(path, "unsupported output format '" + ext + "' (supported: .obj with .mtl and .png, .glb, .ply)");
}

}  // namespace texture
