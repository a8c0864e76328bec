#include "io/mesh_validate.h"

#include <filesystem>

#include "core/error.h"

namespace texture {

// Each format's check is in its own file: io/validate_obj.cpp, validate_off.cpp, validate_ply.cpp,
// validate_stl.cpp, validate_gltf.cpp (glTF and GLB).
void prevalidate_mesh_file(const std::string& path, const std::string& ext, const std::vector<std::uint8_t>& bytes,
                           const MeshCheckOptions& options, MeshNotes* notes) {
  if (bytes.empty()) fail_file(path, "empty file");
  if (ext == ".obj")
    prevalidate_obj(path, bytes);
  else if (ext == ".off")
    prevalidate_off(path, bytes);
  else if (ext == ".ply")
    prevalidate_ply(path, bytes, notes);
  else if (ext == ".stl")
    prevalidate_stl(path, bytes);
  else if (ext == ".glb")
    prevalidate_glb(path, bytes, options, notes);
  else if (ext == ".gltf")
    prevalidate_gltf_json(path, std::string(bytes.begin(), bytes.end()),
                          std::filesystem::path(path).parent_path().string(), nullptr, options, notes);
  else
    fail_file(path, "unsupported mesh format '" + ext + "'");
}

}  // namespace texture
