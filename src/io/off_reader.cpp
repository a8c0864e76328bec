#include "io/off_reader.h"

#include <vector>

#include "core/error.h"
#include "io/exact_weld.h"
#include "io/mesh_validate.h"
#include "io/off_header.h"
#include "io/text_tokens.h"

namespace texture {

using namespace text_tokens;

std::optional<Mesh> read_off(const std::string& path, std::string_view text) {
  OffLines lines(text);
  std::vector<std::string_view> tokens;
  const OffCounts counts = read_off_header(path, lines, tokens, text.size());
  const long long nv = counts.vertices, nf = counts.faces;
  size_t line_number = lines.number();
  auto next_tokens = [&] {
    const bool more = lines.next(tokens);
    line_number = lines.number();
    return more;
  };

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
