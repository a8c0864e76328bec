#include "io/off_reader.h"

#include <vector>

#include "core/error.h"
#include "io/exact_weld.h"
#include "io/mesh_validate.h"
#include "io/text_tokens.h"

namespace texture {

using namespace text_tokens;

std::optional<Mesh> read_off(const std::string& path, std::string_view text) {
  Lines lines(text);
  size_t line_number = 0;
  std::vector<std::string_view> tokens;
  // Content lines: comments ('#' to the end of the line) and blank lines removed.
  auto next_tokens = [&] {
    std::string_view line;
    while (lines.next(line)) {
      line_number = lines.number();
      const size_t hash = line.find('#');
      split_into(hash == std::string_view::npos ? line : line.substr(0, hash), tokens);
      if (!tokens.empty()) return true;
    }
    return false;
  };

  if (!next_tokens()) fail_file(path, "empty file (no OFF header)");
  const std::string_view magic = tokens[0];
  if (magic.size() < 3 || magic.substr(magic.size() - 3) != "OFF")
    fail_file(path, "not an OFF file (the first word is not OFF)");
  const std::string_view prefix = magic.substr(0, magic.size() - 3);
  if (prefix.find_first_not_of("STCN") != std::string_view::npos)
    fail_file(path, "unsupported OFF variant '" + std::string(magic) + "'");
  tokens.erase(tokens.begin());
  if (tokens.empty() && !next_tokens()) fail_file(path, "truncated: no element counts after OFF");
  long long nv = 0, nf = 0;
  if (tokens.size() < 2 || !parse_index(tokens[0], nv) || !parse_index(tokens[1], nf))
    fail_file(path, at_line(line_number) + "expected the vertex and face counts");
  if (nv < 0 || nf < 0) fail_file(path, "negative element count in the header");
  // Every vertex line holds at least "x y z\n" (6 bytes) and every face "3 a b c\n" (8).
  const double needed = 6.0 * nv + 8.0 * nf - 1.0;
  if (static_cast<std::uint64_t>(nv) > kMaxMeshElements || static_cast<std::uint64_t>(nf) > kMaxMeshElements ||
      needed > static_cast<double>(lines.remaining()))
    fail_file(path, "header claims " + std::to_string(nv) + " vertices and " + std::to_string(nf) +
                        " faces, more than the file's " + std::to_string(text.size()) + " bytes can hold");
  if (nv == 0) fail_file(path, "no vertices");
  if (nf == 0) fail_file(path, "has vertices but no faces");

  Mesh mesh;
  std::vector<int> welded(static_cast<size_t>(nv));
  ExactWeld<3> weld(static_cast<size_t>(nv));
  mesh.positions.reserve(static_cast<size_t>(nv));
  for (long long i = 0; i < nv; ++i) {
    if (!next_tokens())
      fail_file(path,
                "truncated: the file ends after " + std::to_string(i) + " of " + std::to_string(nv) + " vertices");
    if (tokens.size() < 3) fail_file(path, at_line(line_number) + "vertex needs 3 numbers");
    float xyz[3];
    for (int k = 0; k < 3; ++k) {
      const Number n = parse_float(tokens[k], xyz[k]);
      if (n == Number::not_a_number)
        fail_file(path, at_line(line_number) + "'" + std::string(tokens[k]) + "' is not a number");
      if (n == Number::not_finite) fail_file(path, at_line(line_number) + "vertex has a NaN or infinite coordinate");
    }
    const Eigen::Vector3f p(xyz[0], xyz[1], xyz[2]);
    if (!p.allFinite()) fail_file(path,
                                  "vertex has a NaN or infinite coordinate");  // overflowed float
    welded[static_cast<size_t>(i)] = weld.find_or_add(p, mesh.positions);
  }
  mesh.faces.reserve(static_cast<size_t>(nf));
  for (long long i = 0; i < nf; ++i) {
    if (!next_tokens())
      fail_file(path, "truncated: the file ends after " + std::to_string(i) + " of " + std::to_string(nf) + " faces");
    long long n = 0;
    if (!parse_index(tokens[0], n) || n < 3 || n > 65536)
      fail_file(path, at_line(line_number) + "bad face vertex count '" + std::string(tokens[0]) + "'");
    if (static_cast<long long>(tokens.size()) < n + 1)
      fail_file(path, at_line(line_number) + "face lists fewer indices than its count");
    if (n > 3) return std::nullopt;  // assimp splits polygons its own way
    int corner[3];
    for (int k = 1; k <= 3; ++k) {
      long long index = 0;
      if (!parse_index(tokens[k], index))
        fail_file(path, at_line(line_number) + "'" + std::string(tokens[k]) + "' is not an index");
      if (index < 0 || index >= nv)
        fail_file(path, at_line(line_number) + "face index " + std::to_string(index) + " is out of range (0.." +
                            std::to_string(nv - 1) + ")");
      corner[k - 1] = welded[static_cast<size_t>(index)];
    }
    mesh.faces.emplace_back(corner[0], corner[1], corner[2]);
  }
  // What assimp's OFF importer gives every file: one unnamed material of its default grey.
  Material material;
  material.diffuse = {0.6f, 0.6f, 0.6f};
  mesh.materials.push_back(material);
  mesh.face_material.assign(mesh.faces.size(), 0);
  return mesh;
}

}  // namespace texture
