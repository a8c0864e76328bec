// Mesh import: OBJ (with vt, several materials, polygons), PLY (ascii / binary), OFF, STL (ascii /
// binary), glTF 2.0 / 1.0 and GLB (version 2 / 1, Draco meshes), read through assimp (plain OBJ and
// triangle OFF files by io/obj_reader, io/off_reader). Assimp is not safe on hostile input, so each
// format is pre-validated (header counts against file size, GLB chunks, glTF accessors, OBJ index
// ranges) before assimp sees it, and the result is validated afterwards (finite coordinates,
// indices in range, at least one non-degenerate face). Every failure is a texture::Error "PATH:
// problem"; what is read but ignored (unknown PLY header lines, shading-only glTF extensions) is
// one "note: PATH: ignored ..." line on stderr.
#pragma once

#include <string>

#include "geometry/mesh.h"

namespace texture {

struct MeshLoadOptions {
  std::string up = "y";       // "y" | "z": "z" rotates a Z-up asset so that +Z becomes +Y
  bool load_textures = true;  // load map_Kd / baseColorTexture images into Material
  // glTF buffers and images outside the model's folder (absolute paths, file: URIs, ../ or links
  // leading out) are refused unless this is set (--allow-external-files).
  bool allow_external_files = false;
  // With load_textures: check each texture file's header (and that it exists) with the same
  // errors, but leave diffuse_texture empty (`texture info`: no decode). Last, so that the
  // brace-initialised {up, load_textures, allow_external_files} of the callers keep their meaning.
  bool texture_headers_only = false;
};

// Positions are welded by exact equality (assimp splits them at UV / normal seams), so that
// topology statistics see the real surface; UVs keep their own index buffer. OBJ and OFF files are
// read by io/obj_reader and io/off_reader (one pass, no assimp) unless they use what only assimp
// reads; the result is the same Mesh either way.
Mesh load_mesh(const std::string& path, const MeshLoadOptions& options = {});
// Every format through assimp: the reference the native readers are tested against.
Mesh load_mesh_with_assimp(const std::string& path, const MeshLoadOptions& options = {});

// The extensions load_mesh accepts (lower case, with the dot), for help texts.
const char* supported_mesh_extensions();

}  // namespace texture
