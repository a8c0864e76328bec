// Small mesh files written byte by byte, for the loader tests and the CLI's bad-input tests.
// A unit cube in every format: 8 corners, 12 triangles (or 6 quads), closed.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace texture::test {

inline void write_file(const std::filesystem::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

inline std::string read_whole(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

inline const std::vector<std::array<float, 3>>& cube_corners() {
  static const std::vector<std::array<float, 3>> c = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                                       {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  return c;
}
// Outward-facing quads (counter-clockwise seen from outside), 0-based.
inline const std::vector<std::array<int, 4>>& cube_quads() {
  static const std::vector<std::array<int, 4>> q = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                                    {2, 3, 7, 6}, {1, 2, 6, 5}, {0, 4, 7, 3}};
  return q;
}

// OBJ cube as quads; with UVs every face gets its own four vt (24 in all: seams everywhere),
// with `materials` faces alternate between two materials of cube.mtl.
inline std::string cube_obj(bool uvs, bool materials = false, const std::string& mtllib = "cube.mtl") {
  std::string s = "# cube\n";
  if (materials) s += "mtllib " + mtllib + "\n";
  for (const auto& c : cube_corners())
    s += "v " + std::to_string(c[0]) + " " + std::to_string(c[1]) + " " + std::to_string(c[2]) + "\n";
  if (uvs)
    for (int f = 0; f < 6; ++f) {
      const float u0 = f / 6.f, u1 = (f + 1) / 6.f - 0.01f;
      s += "vt " + std::to_string(u0) + " 0.1\nvt " + std::to_string(u1) + " 0.1\nvt " + std::to_string(u1) +
           " 0.9\nvt " + std::to_string(u0) + " 0.9\n";
    }
  for (int f = 0; f < 6; ++f) {
    if (materials) s += std::string("usemtl ") + (f % 2 ? "blue" : "red") + "\n";
    s += "f";
    for (int k = 0; k < 4; ++k) {
      s += " " + std::to_string(cube_quads()[f][k] + 1);
      if (uvs) s += "/" + std::to_string(f * 4 + k + 1);
    }
    s += "\n";
  }
  return s;
}

inline std::string cube_mtl(const std::string& texture = "") {
  std::string s = "newmtl red\nKd 1 0 0\n";
  if (!texture.empty()) s += "map_Kd " + texture + "\n";
  s += "newmtl blue\nKd 0 0 1\n";
  if (!texture.empty()) s += "map_Kd " + texture + "\n";
  return s;
}

inline std::string cube_off(const std::string& magic = "OFF") {
  std::string s = "# a comment line\n" + magic + "\n8 6 0\n";
  for (const auto& c : cube_corners()) {
    s += std::to_string(c[0]) + " " + std::to_string(c[1]) + " " + std::to_string(c[2]);
    if (magic == "COFF") s += " 255 0 0 255";
    s += "  # corner\n";
  }
  for (const auto& q : cube_quads())
    s += "4 " + std::to_string(q[0]) + " " + std::to_string(q[1]) + " " + std::to_string(q[2]) + " " + std::to_string(q[3]) + "\n";
  return s;
}

inline std::string ply_header(const std::string& format, long long vertices, long long faces) {
  return "ply\nformat " + format + " 1.0\ncomment cube\nelement vertex " + std::to_string(vertices) +
         "\nproperty float x\nproperty float y\nproperty float z\nelement face " + std::to_string(faces) +
         "\nproperty list uchar int vertex_indices\nend_header\n";
}

inline std::string cube_ply_ascii() {
  std::string s = ply_header("ascii", 8, 6);
  for (const auto& c : cube_corners())
    s += std::to_string(c[0]) + " " + std::to_string(c[1]) + " " + std::to_string(c[2]) + "\n";
  for (const auto& q : cube_quads())
    s += "4 " + std::to_string(q[0]) + " " + std::to_string(q[1]) + " " + std::to_string(q[2]) + " " + std::to_string(q[3]) + "\n";
  return s;
}

template <typename T>
void append_value(std::string& s, T v, bool big_endian) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big_endian) std::reverse(b, b + sizeof(T));
  s.append(b, sizeof(T));
}

inline std::string cube_ply_binary(bool big_endian, int index_override = -1) {
  std::string s = ply_header(big_endian ? "binary_big_endian" : "binary_little_endian", 8, 6);
  for (const auto& c : cube_corners())
    for (float v : c) append_value(s, v, big_endian);
  for (const auto& q : cube_quads()) {
    s.push_back(4);
    for (int i : q) append_value<std::int32_t>(s, index_override >= 0 ? index_override : i, big_endian);
  }
  return s;
}

inline std::vector<std::array<int, 3>> cube_triangles() {
  std::vector<std::array<int, 3>> t;
  for (const auto& q : cube_quads()) {
    t.push_back({q[0], q[1], q[2]});
    t.push_back({q[0], q[2], q[3]});
  }
  return t;
}

inline std::string cube_stl_ascii() {
  std::string s = "solid cube\n";
  for (const auto& t : cube_triangles()) {
    s += "facet normal 0 0 0\nouter loop\n";
    for (int i : t) {
      const auto& c = cube_corners()[i];
      s += "vertex " + std::to_string(c[0]) + " " + std::to_string(c[1]) + " " + std::to_string(c[2]) + "\n";
    }
    s += "endloop\nendfacet\n";
  }
  return s + "endsolid cube\n";
}

inline std::string cube_stl_binary() {
  std::string s(80, ' ');
  s.replace(0, 10, "binary stl");
  append_value<std::uint32_t>(s, static_cast<std::uint32_t>(cube_triangles().size()), false);
  for (const auto& t : cube_triangles()) {
    for (int k = 0; k < 3; ++k) append_value(s, 0.f, false);
    for (int i : t)
      for (float v : cube_corners()[i]) append_value(s, v, false);
    s.append(2, '\0');
  }
  return s;
}

// GLB surgery: splits a GLB into JSON and BIN, lets `edit` change the JSON, and rebuilds it.
inline std::string edit_glb(const std::string& glb, const std::function<void(nlohmann::json&)>& edit) {
  std::uint32_t json_len = 0;
  std::memcpy(&json_len, glb.data() + 12, 4);
  nlohmann::json j = nlohmann::json::parse(glb.substr(20, json_len));
  const std::string rest = glb.substr(20 + json_len);  // BIN chunk with its header
  edit(j);
  std::string text = j.dump();
  while (text.size() % 4) text.push_back(' ');
  std::string out = "glTF";
  append_value<std::uint32_t>(out, 2, false);
  append_value<std::uint32_t>(out, static_cast<std::uint32_t>(12 + 8 + text.size() + rest.size()), false);
  append_value<std::uint32_t>(out, static_cast<std::uint32_t>(text.size()), false);
  out += "JSON";
  return out + text + rest;
}

}  // namespace texture::test
