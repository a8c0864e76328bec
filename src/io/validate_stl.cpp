// The STL pre-check (io/mesh_validate.h): binary triangle counts against the file size, ASCII
// facets and their coordinates.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.h"
#include "io/mesh_validate.h"
#include "io/validate_text.h"

namespace texture {

using namespace mesh_check;

void prevalidate_stl(const std::string& path, const Bytes& bytes) {
  if (bytes.empty()) fail_file(path, "empty file");
  size_t first = 0;
  while (first < bytes.size() && is_space(static_cast<char>(bytes[first]))) ++first;
  const bool says_solid = bytes.size() - first >= 5 && std::memcmp(bytes.data() + first, "solid", 5) == 0;
  std::uint32_t triangles = 0;
  if (bytes.size() >= 84) std::memcpy(&triangles, bytes.data() + 80, 4);  // little-endian by spec
  const bool binary_size_matches = bytes.size() >= 84 && 84 + 50ull * triangles == bytes.size();
  // assimp's own rule: binary when the size matches the header count, even after "solid".
  if (binary_size_matches || !says_solid) {
    if (bytes.size() < 84) fail_file(path, "truncated: too short for a binary STL header");
    if (!binary_size_matches)
      fail_file(path, "binary STL header claims " + std::to_string(triangles) + " triangles (" +
                          std::to_string(84 + 50ull * triangles) + " bytes) but the file has " +
                          std::to_string(bytes.size()) + " bytes");
    if (triangles == 0) fail_file(path, "no faces");
    for (std::uint32_t t = 0; t < triangles; ++t) {
      float v[12];
      std::memcpy(v, bytes.data() + 84 + 50ull * t, sizeof(v));
      for (int k = 3; k < 12; ++k)
        if (!std::isfinite(v[k]))
          fail_file(path, "triangle " + std::to_string(t) + " has a NaN or infinite coordinate");
    }
    return;
  }
  text_tokens::Lines reader(as_text(bytes));
  std::string_view line;
  size_t vertices = 0;
  while (reader.next(line)) {
    const auto tokens = split(line);
    if (tokens.empty() || tokens[0] != "vertex") continue;
    require_coordinates(path, reader.number(), tokens, 1, 3, "vertex");
    ++vertices;
  }
  if (vertices == 0) fail_file(path, "no faces");
  if (vertices % 3 != 0) fail_file(path, "truncated: the vertex count is not a multiple of 3");
}

}  // namespace texture
