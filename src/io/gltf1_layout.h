// glTF 1.0 (and GLB version 1) files are read by assimp's glTF 1 importer,
// which trusts their counts and references as its 2.0 importer does (an
// accessor past its bufferView aborts it). Rather than a second checker, a 1.0
// file is translated to the 2.0 layout (objects keyed by id become arrays, ids
// become indices) and checked by the same glTF 2.0 checks.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace texture {

// The parts of a glTF 1.0 document that assimp reads (buffers, views,
// accessors, meshes, nodes, scenes, images, textures, material texture
// references, skins), in 2.0 layout. Each 1.0 accessor gets a bufferView of its
// own that carries its byteStride. In a GLB version 1
// (`glb_body`) the buffer "binary_glTF" is the body and has no uri. Throws
// Error "PATH: ..." on a dangling id.
nlohmann::json gltf1_in_gltf2_layout(const std::string &path, const nlohmann::json &root, bool glb_body);

}  // namespace texture
