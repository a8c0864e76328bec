// What the text formats' pre-checks share (io/validate_*.cpp; internal to io): tokens split as
// assimp's readers split them, numbers parsed whole, "line N: " message prefixes.
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.h"
#include "io/text_tokens.h"

namespace texture::mesh_check {

using Bytes = std::vector<std::uint8_t>;

using text_tokens::is_space;
using text_tokens::parse_index;  // the OBJ / OFF readers' integer rules

inline std::string_view as_text(const Bytes& bytes) {
  return {reinterpret_cast<const char*>(bytes.data()), bytes.size()};
}

inline std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> tokens;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > start) tokens.push_back(line.substr(start, i - start));
  }
  return tokens;
}

// strtod / strtoll need a terminated string; tokens longer than any sane number are invalid.
inline bool parse_double(std::string_view token, double& value) {
  char buffer[80];
  if (token.empty() || token.size() >= sizeof(buffer)) return false;
  std::memcpy(buffer, token.data(), token.size());
  buffer[token.size()] = '\0';
  char* end = nullptr;
  value = std::strtod(buffer, &end);
  return end == buffer + token.size();
}


inline std::string at_line(size_t line) { return "line " + std::to_string(line) + ": "; }

// Reads `count` finite coordinates from tokens[first...].
inline void require_coordinates(const std::string& path, size_t line, const std::vector<std::string_view>& tokens,
                                size_t first, size_t count, const char* what) {
  if (tokens.size() < first + count)
    fail_file(path, at_line(line) + what + " needs " + std::to_string(count) + " numbers");
  for (size_t k = first; k < first + count; ++k) {
    double v = 0;
    if (!parse_double(tokens[k], v))
      fail_file(path, at_line(line) + "'" + std::string(tokens[k]) + "' is not a number");
    if (!std::isfinite(v)) fail_file(path, at_line(line) + what + " has a NaN or infinite coordinate");
  }
}

}  // namespace texture::mesh_check
