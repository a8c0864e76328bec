// The fuzz input's first byte picks the mesh format (file extension); the rest is the file.
#pragma once

namespace texture::fuzz {

inline const char* const kMeshExtensions[] = {".obj", ".off", ".ply", ".stl", ".glb", ".gltf"};
constexpr int kMeshFormats = 6;

}  // namespace texture::fuzz
