// The OBJ pre-check (io/mesh_validate.h): every line's element and index ranges, forward
// references resolved at the end.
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

namespace {

struct ObjIndexKind {
  const char* name;
  long long count = 0;         // elements seen so far
  long long max_positive = 0;  // largest positive reference (checked at the end: forward refs)
  size_t max_line = 0;
};

}  // namespace

void prevalidate_obj(const std::string& path, const Bytes& bytes) {
  ObjIndexKind kinds[3] = {{"vertex"}, {"texture coordinate"}, {"normal"}};
  size_t faces = 0;
  text_tokens::Lines reader(as_text(bytes));
  std::string_view line;
  while (reader.next(line)) {
    const auto tokens = split(line);
    if (tokens.empty() || tokens[0][0] == '#') continue;
    const std::string_view key = tokens[0];
    if (key == "v") {
      require_coordinates(path, reader.number(), tokens, 1, 3, "vertex");
      ++kinds[0].count;
    } else if (key == "vt") {
      require_coordinates(path, reader.number(), tokens, 1, 1, "texture coordinate");
      ++kinds[1].count;
    } else if (key == "vn") {
      require_coordinates(path, reader.number(), tokens, 1, 3, "normal");
      ++kinds[2].count;
    } else if (key == "f" || key == "l" || key == "p") {
      if (key == "f" && tokens.size() < 4)
        fail_file(path, at_line(reader.number()) + "a face needs at least 3 vertices");
      if (key == "f") ++faces;
      for (size_t t = 1; t < tokens.size(); ++t) {
        // v, v/vt, v//vn, v/vt/vn
        std::string_view rest = tokens[t];
        for (int k = 0; k < 3 && !rest.empty(); ++k) {
          const size_t slash = rest.find('/');
          const std::string_view part = rest.substr(0, slash);
          rest = slash == std::string_view::npos ? std::string_view() : rest.substr(slash + 1);
          if (part.empty()) {
            if (k == 0) fail_file(path, at_line(reader.number()) + "face corner without a vertex index");
            continue;
          }
          long long index = 0;
          if (!parse_index(part, index))
            fail_file(path, at_line(reader.number()) + "'" + std::string(part) + "' is not an index");
          ObjIndexKind& kind = kinds[k];
          if (index == 0)
            fail_file(path, at_line(reader.number()) + std::string(kind.name) + " index 0 (OBJ indices start at 1)");
          // Compared as `index < -count`: negating the index itself overflows for INT64_MIN.
          if (index < 0 && index < -kind.count)
            fail_file(path, at_line(reader.number()) + std::string(kind.name) + " index " + std::to_string(index) +
                                " points before the first " + kind.name);
          if (index > kind.max_positive) {
            kind.max_positive = index;
            kind.max_line = reader.number();
          }
        }
      }
    }
  }
  for (const auto& kind : kinds)
    if (kind.max_positive > kind.count)
      fail_file(path, at_line(kind.max_line) + std::string(kind.name) + " index " + std::to_string(kind.max_positive) +
                          " is out of range (the file has " + std::to_string(kind.count) + ")");
  if (kinds[0].count == 0) fail_file(path, "no vertices (not an OBJ file?)");
  if (faces == 0) fail_file(path, "has vertices but no faces");
  if (static_cast<std::uint64_t>(kinds[0].count) > kMaxMeshElements) fail_file(path, "too many vertices");
}

}  // namespace texture
