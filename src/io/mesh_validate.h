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

// What a pre-check may trust. External glTF files (buffers, images) are refused when they are
// absolute, `file:` URIs or resolve (links followed) outside the model's folder, unless
// `allow_external_files` (trusted local use).
struct MeshCheckOptions {
  bool allow_external_files = false;
};

// What a pre-check accepted but will not use (unknown PLY header lines, shading-only glTF
// extensions), one line each, "PATH: ignored ...": the caller says it, the check stays quiet.
using MeshNotes = std::vector<std::string>;

// Deeper glTF node chains are refused: assimp builds its node tree recursively (a 100,000-deep
// chain overflows its stack).
constexpr std::uint64_t kMaxGltfNodeDepth = 4096;

// `ext` is the lower-case extension with its dot (".obj", ".glb", ...). Throws Error.
void prevalidate_mesh_file(const std::string& path, const std::string& ext, const std::vector<std::uint8_t>& bytes,
                           const MeshCheckOptions& options = {}, MeshNotes* notes = nullptr);

void prevalidate_obj(const std::string& path, const std::vector<std::uint8_t>& bytes);
void prevalidate_off(const std::string& path, const std::vector<std::uint8_t>& bytes);
void prevalidate_ply(const std::string& path, const std::vector<std::uint8_t>& bytes, MeshNotes* notes = nullptr);
void prevalidate_stl(const std::string& path, const std::vector<std::uint8_t>& bytes);
// GLB version 2, and version 1 (glTF 1.0 with KHR_binary_glTF).
void prevalidate_glb(const std::string& path, const std::vector<std::uint8_t>& bytes,
                     const MeshCheckOptions& options = {}, MeshNotes* notes = nullptr);
// A GLB version 1 that ends before the length its header declares, padded with zeros to that
// length: assimp refuses the short file, and prevalidate_glb has checked that nothing the file
// uses lies in the padding. Empty for any other file.
std::vector<std::uint8_t> padded_short_glb1(const std::vector<std::uint8_t>& bytes);
// glTF 2.0, and 1.0 (checked in the 2.0 layout it is translated to). `base_dir` resolves
// external buffer URIs; `bin` is the GLB BIN chunk (null for .gltf).
void prevalidate_gltf_json(const std::string& path, const std::string& json_text, const std::string& base_dir,
                           const std::vector<std::uint8_t>* bin, const MeshCheckOptions& options = {},
                           MeshNotes* notes = nullptr);

}  // namespace texture
