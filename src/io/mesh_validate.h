// Checks a mesh file BEFORE assimp parses it. Assimp trusts header counts, chunk lengths and
// accessor ranges, so a hostile or truncated file can make it allocate absurdly, read past a
// buffer or crash; these checks turn every such file into a texture::Error "PATH: problem".
// Each check is a full, cheap scan of the format's structure (no geometry is kept).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace texture {

// Element counts above this are refused outright: indices are stored as int32.
constexpr std::uint64_t kMaxMeshElements = 1ull << 28;

// `ext` is the lower-case extension with its dot (".obj", ".glb", ...). Throws Error.
void prevalidate_mesh_file(const std::string& path, const std::string& ext,
                           const std::vector<std::uint8_t>& bytes);

void prevalidate_obj(const std::string& path, const std::vector<std::uint8_t>& bytes);
void prevalidate_off(const std::string& path, const std::vector<std::uint8_t>& bytes);
void prevalidate_ply(const std::string& path, const std::vector<std::uint8_t>& bytes);
void prevalidate_stl(const std::string& path, const std::vector<std::uint8_t>& bytes);
void prevalidate_glb(const std::string& path, const std::vector<std::uint8_t>& bytes);
// `base_dir` resolves external buffer URIs; `bin` is the GLB BIN chunk (null for .gltf).
void prevalidate_gltf_json(const std::string& path, const std::string& json_text,
                           const std::string& base_dir, const std::vector<std::uint8_t>* bin);

}  // namespace texture
