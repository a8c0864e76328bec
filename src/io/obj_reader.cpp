#include "io/obj_reader.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string_view>

#include "core/error.h"
#include "core/file_util.h"
#include "io/mesh_validate.h"
#include "io/text_tokens.h"

namespace fs = std::filesystem;

namespace texture {
namespace {
using namespace text_tokens;

struct IndexKind {
  const char* name;
  long long count = 0;         // lines seen so far
  long long max_positive = 0;  // largest 1-based reference (forward references are checked at the end)
  size_t max_line = 0;
};

// The MTL subset whose meaning is unambiguous: newmtl NAME, Kd r g b, map_Kd FILE. Anything else
// that names a material or texture differently (options, names with spaces, twice the same name)
// returns false: assimp reads it.
bool read_mtl(const fs::path& file, std::vector<ObjMaterial>& materials) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return false;
  const std::vector<std::uint8_t> bytes = read_file_bytes(file.string());
  std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  std::vector<std::string_view> tokens;
  ObjMaterial* current = nullptr;
  Lines lines(text);
  std::string_view line;
  while (lines.next(line)) {
    split_into(line, tokens);
    if (tokens.empty() || tokens[0][0] == '#') continue;
    if (tokens[0] == "newmtl") {
      if (tokens.size() != 2) return false;
      for (const ObjMaterial& m : materials)
        if (m.name == tokens[1]) return false;
      materials.push_back({std::string(tokens[1]), {0.6f, 0.6f, 0.6f}, ""});
      current = &materials.back();
    } else if (tokens[0] == "Kd") {
      if (!current || tokens.size() != 4) return false;
      for (int k = 0; k < 3; ++k)
        if (parse_float(tokens[1 + k], current->diffuse[k]) != Number::ok) return false;
    } else if (tokens[0] == "map_Kd") {
      if (!current || tokens.size() != 2 || tokens[1][0] == '-') return false;
      current->texture = std::string(tokens[1]);
    }
  }
  return true;
}

}  // namespace

std::optional<ObjContents> read_obj(const std::string& path, std::string_view text) {
  ObjContents out;
  PolygonSoup& soup = out.soup;
  out.materials.push_back({"DefaultMaterial", {0.6f, 0.6f, 0.6f}, ""});
  IndexKind kinds[3] = {{"vertex"}, {"texture coordinate"}, {"normal"}};
  std::int32_t material = 0;
  bool mtllib_seen = false;
  int corner_form = -1;  // bit 1: texture coordinate, bit 2: normal; the same on every corner

  // Sizes guessed from the byte count, so that a large file does not regrow its arrays.
  soup.positions.reserve(text.size() / 64);
  soup.corner_position.reserve(text.size() / 16);
  std::vector<std::string_view> tokens;
  Lines lines(text);
  std::string_view line;
  while (lines.next(line)) {
    const size_t line_number = lines.number();
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (!line.empty() && line.back() == '\\') return std::nullopt;  // a continued line
    split_into(line, tokens);
    if (tokens.empty() || tokens[0][0] == '#') continue;
    const std::string_view key = tokens[0];
    const size_t numbers = tokens.size() - 1;

    auto coordinates = [&](size_t count, const char* what, float* values) {
      if (numbers < count)
        fail_file(path, at_line(line_number) + what + " needs " + std::to_string(count) + " numbers");
      for (size_t k = 0; k < count; ++k) {
        const Number n = parse_float(tokens[1 + k], values[k]);
        if (n == Number::not_a_number)
          fail_file(path, at_line(line_number) + "'" + std::string(tokens[1 + k]) + "' is not a number");
        if (n == Number::not_finite) fail_file(path, at_line(line_number) + what + " has a NaN or infinite coordinate");
      }
    };

    if (key == "v") {
      float xyz[4];
      coordinates(3, "vertex", xyz);
      if (numbers == 4) {  // homogeneous: assimp divides by w
        if (parse_float(tokens[4], xyz[3]) != Number::ok || xyz[3] == 0.f) return std::nullopt;
        for (int k = 0; k < 3; ++k) xyz[k] /= xyz[3];
      }
      soup.positions.emplace_back(xyz[0], xyz[1], xyz[2]);
      ++kinds[0].count;
    } else if (key == "vt") {
      float uv[2] = {0.f, 0.f};
      coordinates(1, "texture coordinate", uv);
      if (numbers >= 2 && parse_float(tokens[2], uv[1]) != Number::ok) return std::nullopt;
      soup.uvs.emplace_back(uv[0], uv[1]);
      ++kinds[1].count;
    } else if (key == "vn") {
      float n[3];
      coordinates(3, "normal", n);
      soup.normals.emplace_back(n[0], n[1], n[2]);
      ++kinds[2].count;
    } else if (key == "f") {
      if (numbers < 3) fail_file(path, at_line(line_number) + "a face needs at least 3 vertices");
      if (numbers > 4) return std::nullopt;  // assimp's ear clipping decides those
      soup.polygon_start.push_back(static_cast<std::uint32_t>(soup.corner_position.size()));
      soup.polygon_material.push_back(material);
      for (size_t t = 1; t < tokens.size(); ++t) {
        std::string_view rest = tokens[t];
        std::int32_t resolved[3] = {-1, -1, -1};
        for (int k = 0; k < 3 && !rest.empty(); ++k) {
          const size_t slash = rest.find('/');
          const std::string_view part = rest.substr(0, slash);
          rest = slash == std::string_view::npos ? std::string_view() : rest.substr(slash + 1);
          if (part.empty()) {
            if (k == 0) fail_file(path, at_line(line_number) + "face corner without a vertex index");
            continue;
          }
          long long index = 0;
          if (!parse_index(part, index))
            fail_file(path, at_line(line_number) + "'" + std::string(part) + "' is not an index");
          IndexKind& kind = kinds[k];
          if (index == 0)
            fail_file(path, at_line(line_number) + std::string(kind.name) + " index 0 (OBJ indices start at 1)");
          // Compared as `index < -count`: negating the index itself overflows for INT64_MIN.
          if (index < 0 && index < -kind.count)
            fail_file(path, at_line(line_number) + std::string(kind.name) + " index " + std::to_string(index) +
                                " points before the first " + kind.name);
          if (index > kind.max_positive) {
            kind.max_positive = index;
            kind.max_line = line_number;
          }
          // Positive indices beyond kMaxMeshElements are refused below (count limit).
          resolved[k] =
              static_cast<std::int32_t>(index > 0 ? std::min<long long>(index - 1, INT32_MAX) : kind.count + index);
        }
        if (!rest.empty()) return std::nullopt;  // a fourth index part
        const int form = (resolved[1] >= 0 ? 1 : 0) | (resolved[2] >= 0 ? 2 : 0);
        if (corner_form < 0) corner_form = form;
        if (form != corner_form) return std::nullopt;  // assimp fills the gaps its own way
        soup.corner_position.push_back(resolved[0]);
        soup.corner_uv.push_back(resolved[1]);
        soup.corner_normal.push_back(resolved[2]);
      }
    } else if (key == "l" || key == "p") {
      return std::nullopt;  // assimp reorders what shares a mesh with lines and
                            // points
    } else if (key == "usemtl") {
      if (numbers != 1) return std::nullopt;
      material = -1;
      for (size_t m = 0; m < out.materials.size() && material < 0; ++m)
        if (out.materials[m].name == tokens[1]) material = static_cast<std::int32_t>(m);
      if (material < 0) {  // unknown: a material of that name with the default
                           // colour, as assimp
        material = static_cast<std::int32_t>(out.materials.size());
        out.materials.push_back({std::string(tokens[1]), {0.6f, 0.6f, 0.6f}, ""});
      }
    } else if (key == "mtllib") {
      if (numbers != 1 || mtllib_seen) return std::nullopt;
      mtllib_seen = true;
      const fs::path mtl{std::string(tokens[1])};
      if (mtl.is_absolute() || !read_mtl(fs::path(path).parent_path() / mtl, out.materials)) return std::nullopt;
    }
  }
  for (const auto& kind : kinds)
    if (kind.max_positive > kind.count)
      fail_file(path, at_line(kind.max_line) + std::string(kind.name) + " index " + std::to_string(kind.max_positive) +
                          " is out of range (the file has " + std::to_string(kind.count) + ")");
  if (kinds[0].count == 0) fail_file(path, "no vertices (not an OBJ file?)");
  if (soup.polygon_start.empty()) fail_file(path, "has vertices but no faces");
  if (static_cast<std::uint64_t>(kinds[0].count) > kMaxMeshElements) fail_file(path, "too many vertices");
  return out;
}

}  // namespace texture
