// The PLY pre-check (io/mesh_validate.h): the header's elements and properties, their sizes
// against the file (ASCII and binary), list lengths and index ranges.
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

enum class PlyType { I8, U8, I16, U16, I32, U32, F32, F64 };

bool ply_type(std::string_view name, PlyType& type) {
  static const std::pair<const char*, PlyType> names[] = {
      {"char", PlyType::I8},   {"int8", PlyType::I8},     {"uchar", PlyType::U8},   {"uint8", PlyType::U8},
      {"short", PlyType::I16}, {"int16", PlyType::I16},   {"ushort", PlyType::U16}, {"uint16", PlyType::U16},
      {"int", PlyType::I32},   {"int32", PlyType::I32},   {"uint", PlyType::U32},   {"uint32", PlyType::U32},
      {"float", PlyType::F32}, {"float32", PlyType::F32}, {"double", PlyType::F64}, {"float64", PlyType::F64}};
  for (const auto& [n, t] : names)
    if (name == n) {
      type = t;
      return true;
    }
  return false;
}

size_t ply_size(PlyType t) {
  switch (t) {
    case PlyType::I8:
    case PlyType::U8: return 1;
    case PlyType::I16:
    case PlyType::U16: return 2;
    case PlyType::I32:
    case PlyType::U32:
    case PlyType::F32: return 4;
    case PlyType::F64: return 8;
  }
  return 1;
}

bool ply_is_integer(PlyType t) { return t != PlyType::F32 && t != PlyType::F64; }

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::F32;
  bool is_list = false;
  PlyType count_type = PlyType::U8;
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

enum class PlyFormat { Ascii, BinaryLE, BinaryBE };

// Values of the body, in order, either from binary bytes or from ascii tokens.
class PlyValues {
 public:
  PlyValues(const std::string& path, const Bytes& bytes, size_t start, PlyFormat format)
      : path_(path), bytes_(bytes), pos_(start), format_(format) {}

  double read(PlyType type) {
    if (format_ == PlyFormat::Ascii) return read_ascii(type);
    const size_t n = ply_size(type);
    if (bytes_.size() - pos_ < n) fail_file(path_, "truncated: the PLY body ends early");
    std::uint8_t raw[8];
    std::memcpy(raw, bytes_.data() + pos_, n);
    pos_ += n;
    const bool little_host = [] {
      const std::uint16_t one = 1;
      return *reinterpret_cast<const std::uint8_t*>(&one) == 1;
    }();
    if ((format_ == PlyFormat::BinaryLE) != little_host) std::reverse(raw, raw + n);
    switch (type) {
      case PlyType::I8: {
        std::int8_t v;
        std::memcpy(&v, raw, 1);
        return v;
      }
      case PlyType::U8: return raw[0];
      case PlyType::I16: {
        std::int16_t v;
        std::memcpy(&v, raw, 2);
        return v;
      }
      case PlyType::U16: {
        std::uint16_t v;
        std::memcpy(&v, raw, 2);
        return v;
      }
      case PlyType::I32: {
        std::int32_t v;
        std::memcpy(&v, raw, 4);
        return v;
      }
      case PlyType::U32: {
        std::uint32_t v;
        std::memcpy(&v, raw, 4);
        return v;
      }
      case PlyType::F32: {
        float v;
        std::memcpy(&v, raw, 4);
        return v;
      }
      case PlyType::F64: {
        double v;
        std::memcpy(&v, raw, 8);
        return v;
      }
    }
    return 0;
  }
  size_t remaining() const { return bytes_.size() - pos_; }

  // ASCII: assimp reads one element a line, so a row's values must be on one line, all of them:
  // a row that runs short or long makes it read the next row's values as a face's (a face of
  // 0 corners, which its triangulation aborts on; found by fuzz/mesh_loader_fuzz).
  void begin_row() { row_start_ = true; }
  void end_row(const std::string& element, std::uint64_t index) {
    if (format_ != PlyFormat::Ascii) return;
    while (pos_ < bytes_.size() && bytes_[pos_] != '\n' && is_space(static_cast<char>(bytes_[pos_]))) ++pos_;
    if (pos_ < bytes_.size() && bytes_[pos_] != '\n')
      fail_file(path_, element + " " + std::to_string(index) + ": more values on its line than its properties");
  }

 private:
  double read_ascii(PlyType type) {
    while (pos_ < bytes_.size() && is_space(static_cast<char>(bytes_[pos_]))) {
      if (bytes_[pos_] == '\n' && !row_start_) fail_file(path_, "a PLY row ends before its properties do");
      ++pos_;
    }
    row_start_ = false;
    const size_t start = pos_;
    while (pos_ < bytes_.size() && !is_space(static_cast<char>(bytes_[pos_]))) ++pos_;
    if (pos_ == start) fail_file(path_, "truncated: the PLY body ends early");
    const std::string_view token(reinterpret_cast<const char*>(bytes_.data()) + start, pos_ - start);
    double v = 0;
    if (!parse_double(token, v)) fail_file(path_, "'" + std::string(token) + "' is not a number in the PLY body");
    if (ply_is_integer(type) && v != std::floor(v))
      fail_file(path_, "'" + std::string(token) + "' is not an integer in the PLY body");
    return v;
  }

  const std::string& path_;
  const Bytes& bytes_;
  size_t pos_;
  PlyFormat format_;
  bool row_start_ = true;
};

}  // namespace

void prevalidate_ply(const std::string& path, const Bytes& bytes, MeshNotes* notes) {
  text_tokens::Lines reader(as_text(bytes));
  std::string_view line;
  if (!reader.next(line) || split(line).empty() || split(line)[0] != "ply")
    fail_file(path, "not a PLY file (no 'ply' magic)");
  PlyFormat format = PlyFormat::Ascii;
  bool have_format = false, ended = false;
  std::vector<PlyElement> elements;
  size_t ignored_lines = 0;
  std::string first_ignored;
  while (reader.next(line)) {
    if (reader.number() > 10000) fail_file(path, "PLY header is too long");
    const auto t = split(line);
    if (t.empty() || t[0] == "comment" || t[0] == "obj_info") continue;
    if (t[0] == "end_header") {
      ended = true;
      break;
    }
    if (t[0] == "format") {
      if (t.size() < 2) fail_file(path, at_line(reader.number()) + "bad format line");
      if (t[1] == "ascii")
        format = PlyFormat::Ascii;
      else if (t[1] == "binary_little_endian")
        format = PlyFormat::BinaryLE;
      else if (t[1] == "binary_big_endian")
        format = PlyFormat::BinaryBE;
      else
        fail_file(path, at_line(reader.number()) + "unknown PLY format '" + std::string(t[1]) + "'");
      have_format = true;
    } else if (t[0] == "element") {
      long long count = 0;
      if (t.size() < 3 || !parse_index(t[2], count) || count < 0)
        fail_file(path, at_line(reader.number()) + "bad element line");
      if (static_cast<std::uint64_t>(count) > kMaxMeshElements)
        fail_file(path, at_line(reader.number()) + "absurd element count " + std::to_string(count));
      elements.push_back({std::string(t[1]), static_cast<std::uint64_t>(count), {}});
    } else if (t[0] == "property") {
      if (elements.empty()) fail_file(path, at_line(reader.number()) + "property before any element");
      PlyProperty p;
      bool ok = false;
      if (t.size() >= 5 && t[1] == "list") {
        p.is_list = true;
        ok = ply_type(t[2], p.count_type) && ply_is_integer(p.count_type) && ply_type(t[3], p.type);
        p.name = std::string(t[4]);
      } else if (t.size() >= 3) {
        ok = ply_type(t[1], p.type);
        p.name = std::string(t[2]);
      }
      if (!ok) fail_file(path, at_line(reader.number()) + "bad property line");
      elements.back().properties.push_back(p);
    } else if (!elements.empty()) {
      // Among the properties assimp misreads the element (found by trying): refused there.
      fail_file(path, at_line(reader.number()) + "unknown PLY header keyword '" + std::string(t[0]) + "'");
    } else {
      // Old exporters write free text without `comment` before the elements ("Created by
      // Blender 2.49 ..."); assimp skips such lines, so they are ignored here too (and said so).
      if (ignored_lines++ == 0) {
        std::string_view shown = line.substr(0, 60);
        while (!shown.empty() && is_space(shown.back())) shown.remove_suffix(1);
        first_ignored = at_line(reader.number()) + "'" + std::string(shown) + "'";
      }
    }
  }
  if (ignored_lines > 0 && notes) {
    notes->push_back(path + ": ignored " + std::to_string(ignored_lines) + " unrecognised PLY header line" +
                     (ignored_lines == 1 ? "" : "s") + " (" + first_ignored + ")");
  }
  if (!ended) fail_file(path, "truncated: the PLY header has no end_header");
  if (!have_format) fail_file(path, "PLY header has no format line");
  const size_t body = bytes.size() - reader.remaining();

  // Size check first, so an absurd count fails fast with a clear message.
  double min_bytes = 0;
  std::uint64_t vertices = 0;
  bool have_vertex = false;
  for (const auto& e : elements) {
    if (e.count > 0 && e.properties.empty()) fail_file(path, "element '" + e.name + "' has no properties");
    double per = 0;
    for (const auto& p : e.properties)
      per += format == PlyFormat::Ascii ? 2.0 : static_cast<double>(ply_size(p.is_list ? p.count_type : p.type));
    min_bytes += per * static_cast<double>(e.count);
    if (e.name == "vertex") {
      vertices = e.count;
      have_vertex = true;
    }
  }
  if (min_bytes > static_cast<double>(reader.remaining()) + 1.0)
    fail_file(path, "header element counts need at least " + std::to_string(static_cast<long long>(min_bytes)) +
                        " bytes but the body has " + std::to_string(reader.remaining()));
  if (!have_vertex || vertices == 0) fail_file(path, "no vertices");
  bool have_faces = false;
  for (const auto& e : elements)
    have_faces = have_faces || ((e.name == "face" || e.name == "tristrips") && e.count > 0);
  if (!have_faces) fail_file(path, "has vertices but no faces");

  PlyValues values(path, bytes, body, format);
  for (const auto& e : elements) {
    const bool is_vertex = e.name == "vertex";
    const bool has_faces = e.name == "face" || e.name == "tristrips";
    const long long min_index = e.name == "tristrips" ? -1 : 0;  // -1 restarts a strip
    for (std::uint64_t i = 0; i < e.count; ++i) {
      values.begin_row();
      for (const auto& p : e.properties) {
        if (!p.is_list) {
          const double v = values.read(p.type);
          if (is_vertex && (p.name == "x" || p.name == "y" || p.name == "z") && !std::isfinite(v))
            fail_file(path, "vertex " + std::to_string(i) + " has a NaN or infinite coordinate");
          continue;
        }
        const double n = values.read(p.count_type);
        if (n < 0 || n > 65536)
          fail_file(path, "bad list length " + std::to_string(n) + " in element '" + e.name + "'");
        const bool is_index_list = has_faces && (p.name == "vertex_indices" || p.name == "vertex_index");
        // assimp's triangulation aborts (ai_assert) on faces of 0-2 corners: refuse them.
        if (is_index_list && e.name == "face" && n < 3)
          fail_file(path, "face " + std::to_string(i) + " has " + std::to_string(static_cast<long long>(n)) +
                              " vertices (a face needs at least 3)");
        for (long long k = 0; k < static_cast<long long>(n); ++k) {
          const double v = values.read(p.type);
          if (is_index_list && (v < min_index || v >= static_cast<double>(vertices)))
            fail_file(path, e.name + " " + std::to_string(i) + ": vertex index " +
                                std::to_string(static_cast<long long>(v)) + " is out of range (" +
                                std::to_string(vertices) + " vertices)");
        }
      }
      values.end_row(e.name, i);
    }
  }
}

}  // namespace texture
