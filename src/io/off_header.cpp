#include "io/off_header.h"

#include <cstdint>

#include "core/error.h"
#include "io/mesh_validate.h"

namespace texture {

OffCounts read_off_header(const std::string& path, OffLines& lines, std::vector<std::string_view>& tokens,
                          std::size_t file_size) {
  if (!lines.next(tokens)) fail_file(path, "empty file (no OFF header)");
  const std::string_view magic = tokens[0];
  if (magic.size() < 3 || magic.substr(magic.size() - 3) != "OFF")
    fail_file(path, "not an OFF file (the first word is not OFF)");
  const std::string_view prefix = magic.substr(0, magic.size() - 3);
  if (prefix.find_first_not_of("STCN") != std::string_view::npos)
    fail_file(path, "unsupported OFF variant '" + std::string(magic) + "'");
  tokens.erase(tokens.begin());
  if (tokens.empty() && !lines.next(tokens)) fail_file(path, "truncated: no element counts after OFF");
  OffCounts c;
  if (tokens.size() < 2 || !text_tokens::parse_index(tokens[0], c.vertices) ||
      !text_tokens::parse_index(tokens[1], c.faces))
    fail_file(path, text_tokens::at_line(lines.number()) + "expected the vertex and face counts");
  if (c.vertices < 0 || c.faces < 0) fail_file(path, "negative element count in the header");
  // Every vertex line holds at least "x y z\n" (6 bytes) and every face "3 a b c\n" (8).
  const double needed = 6.0 * c.vertices + 8.0 * c.faces - 1.0;
  if (static_cast<std::uint64_t>(c.vertices) > kMaxMeshElements ||
      static_cast<std::uint64_t>(c.faces) > kMaxMeshElements || needed > static_cast<double>(lines.remaining()))
    fail_file(path, "header claims " + std::to_string(c.vertices) + " vertices and " + std::to_string(c.faces) +
                        " faces, more than the file's " + std::to_string(file_size) + " bytes can hold");
  if (c.vertices == 0) fail_file(path, "no vertices");
  if (c.faces == 0) fail_file(path, "has vertices but no faces");
  return c;
}

}  // namespace texture
