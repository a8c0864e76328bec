// The OFF pre-check (io/mesh_validate.h): the header (io/off_header.h, shared with the one-pass
// reader), then every vertex and face line.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.h"
#include "io/mesh_validate.h"
#include "io/off_header.h"
#include "io/validate_text.h"

namespace texture {

using namespace mesh_check;

void prevalidate_off(const std::string& path, const Bytes& bytes) {
  OffLines reader(as_text(bytes));
  std::vector<std::string_view> tokens;
  const OffCounts counts = read_off_header(path, reader, tokens, bytes.size());
  const long long nv = counts.vertices, nf = counts.faces;
  for (long long i = 0; i < nv; ++i) {
    if (!reader.next(tokens))
      fail_file(path,
                "truncated: the file ends after " + std::to_string(i) + " of " + std::to_string(nv) + " vertices");
    require_coordinates(path, reader.number(), tokens, 0, 3, "vertex");
  }
  for (long long i = 0; i < nf; ++i) {
    if (!reader.next(tokens))
      fail_file(path, "truncated: the file ends after " + std::to_string(i) + " of " + std::to_string(nf) + " faces");
    long long n = 0;
    if (!parse_index(tokens[0], n) || n < 3 || n > 65536)
      fail_file(path, at_line(reader.number()) + "bad face vertex count '" + std::string(tokens[0]) + "'");
    if (static_cast<long long>(tokens.size()) < n + 1)
      fail_file(path, at_line(reader.number()) + "face lists fewer indices than its count");
    for (long long k = 1; k <= n; ++k) {
      long long index = 0;
      if (!parse_index(tokens[k], index))
        fail_file(path, at_line(reader.number()) + "'" + std::string(tokens[k]) + "' is not an index");
      if (index < 0 || index >= nv)
        fail_file(path, at_line(reader.number()) + "face index " + std::to_string(index) + " is out of range (0.." +
                            std::to_string(nv - 1) + ")");
    }
  }
}

}  // namespace texture
