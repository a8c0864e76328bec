#include "io/safetensors.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fcntl.h>
#include <limits>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/file_util.h"

namespace texture {
namespace {

using json = nlohmann::json;

// The format's own limit (the reference implementation refuses larger headers): it keeps a
// hostile length field from making us allocate or parse gigabytes.
constexpr std::uint64_t kMaxHeaderBytes = 100ull * 1000 * 1000;

struct DTypeInfo {
  DType dtype;
  const char* name;
  std::size_t size;
};
constexpr DTypeInfo kDTypes[] = {
    {DType::F64, "F64", 8}, {DType::F32, "F32", 4}, {DType::F16, "F16", 2}, {DType::BF16, "BF16", 2},
    {DType::I64, "I64", 8}, {DType::I32, "I32", 4}, {DType::I16, "I16", 2}, {DType::I8, "I8", 1},
    {DType::U8, "U8", 1},   {DType::BOOL, "BOOL", 1},
};

bool parse_dtype(const std::string& name, DType& out) {
  for (const auto& d : kDTypes) {
    if (name == d.name) {
      out = d.dtype;
      return true;
    }
  }
  return false;
}

std::uint64_t read_le_u64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

// IEEE half -> float, including subnormals, infinities and NaN. Hand-written because the io
// layer must not depend on libtorch (c10::Half) and no small library is linked for it.
float half_to_float(std::uint16_t h) {
  const std::uint32_t sign = static_cast<std::uint32_t>(h & 0x8000u) << 16;
  std::uint32_t exponent = (h >> 10) & 0x1Fu;
  std::uint32_t mantissa = h & 0x3FFu;
  std::uint32_t bits;
  if (exponent == 0x1F) {
    bits = sign | 0x7F800000u | (mantissa << 13);
  } else if (exponent == 0) {
    if (mantissa == 0) {
      bits = sign;
    } else {  // subnormal: renormalise
      int e = -1;
      do {
        ++e;
        mantissa <<= 1;
      } while ((mantissa & 0x400u) == 0);
      mantissa &= 0x3FFu;
      bits = sign | (static_cast<std::uint32_t>(127 - 15 - e) << 23) | (mantissa << 13);
    }
  } else {
    bits = sign | ((exponent + (127 - 15)) << 23) | (mantissa << 13);
  }
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

float bf16_to_float(std::uint16_t b) {
  const std::uint32_t bits = static_cast<std::uint32_t>(b) << 16;
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

template <typename T>
T load(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));  // the data may be unaligned inside the mapping
  return v;
}

// Calls f(i, value_as_double_or_int) for every element, in the dtype's natural C++ type.
template <typename F>
void for_each_element(const TensorView& t, F&& f) {
  const std::int64_t n = t.numel();
  const std::uint8_t* p = t.data;
  switch (t.dtype) {
    case DType::F64:
      for (std::int64_t i = 0; i < n; ++i) f(i, load<double>(p + 8 * i));
      break;
    case DType::F32:
      for (std::int64_t i = 0; i < n; ++i) f(i, load<float>(p + 4 * i));
      break;
    case DType::F16:
      for (std::int64_t i = 0; i < n; ++i) f(i, half_to_float(load<std::uint16_t>(p + 2 * i)));
      break;
    case DType::BF16:
      for (std::int64_t i = 0; i < n; ++i) f(i, bf16_to_float(load<std::uint16_t>(p + 2 * i)));
      break;
    case DType::I64:
      for (std::int64_t i = 0; i < n; ++i) f(i, load<std::int64_t>(p + 8 * i));
      break;
    case DType::I32:
      for (std::int64_t i = 0; i < n; ++i) f(i, load<std::int32_t>(p + 4 * i));
      break;
    case DType::I16:
      for (std::int64_t i = 0; i < n; ++i) f(i, load<std::int16_t>(p + 2 * i));
      break;
    case DType::I8:
      for (std::int64_t i = 0; i < n; ++i) f(i, load<std::int8_t>(p + i));
      break;
    case DType::U8:
      for (std::int64_t i = 0; i < n; ++i) f(i, p[i]);
      break;
    case DType::BOOL:
      for (std::int64_t i = 0; i < n; ++i) f(i, static_cast<std::uint8_t>(p[i] != 0));
      break;
  }
}

std::uint64_t json_unsigned(const json& v, const std::string& what, const std::string& field) {
  if (v.is_number_unsigned()) return v.get<std::uint64_t>();
  if (v.is_number_integer()) {
    const auto i = v.get<std::int64_t>();
    if (i < 0) fail(what + ": " + field + " is negative");
    return static_cast<std::uint64_t>(i);
  }
  fail(what + ": " + field + " is not a non-negative integer");
}

struct ParsedEntry {
  TensorView view;
  std::uint64_t begin = 0, end = 0;
};

// The one validation path: everything open(), parse_safetensors() and the fuzz target accept
// goes through here. `where` prefixes every message ("PATH: ...").
std::pair<std::vector<ParsedEntry>, std::map<std::string, std::string>> parse_header(
    const char* text, std::size_t size, std::uint64_t data_size, const std::string& where) {
  json header = json::parse(text, text + size, nullptr, /*allow_exceptions=*/false);
  if (header.is_discarded()) fail(where + ": safetensors header is not valid JSON");
  if (!header.is_object()) fail(where + ": safetensors header is not a JSON object");

  std::vector<ParsedEntry> entries;
  std::map<std::string, std::string> metadata;
  for (auto it = header.begin(); it != header.end(); ++it) {
    const std::string& name = it.key();
    const json& value = it.value();
    if (name == "__metadata__") {
      if (!value.is_object()) fail(where + ": __metadata__ is not a JSON object");
      for (auto m = value.begin(); m != value.end(); ++m) {
        if (!m.value().is_string()) fail(where + ": __metadata__ value of '" + m.key() + "' is not a string");
        metadata[m.key()] = m.value().get<std::string>();
      }
      continue;
    }
    const std::string what = where + ": tensor '" + name + "'";
    if (!value.is_object()) fail(what + " is not a JSON object");
    const auto dtype_it = value.find("dtype");
    const auto shape_it = value.find("shape");
    const auto offsets_it = value.find("data_offsets");
    if (dtype_it == value.end() || !dtype_it->is_string()) fail(what + ": missing or non-string dtype");
    if (shape_it == value.end() || !shape_it->is_array()) fail(what + ": missing or non-array shape");
    if (offsets_it == value.end() || !offsets_it->is_array() || offsets_it->size() != 2)
      fail(what + ": data_offsets is not a [begin, end] pair");

    ParsedEntry e;
    e.view.name = name;
    if (!parse_dtype(dtype_it->get<std::string>(), e.view.dtype))
      fail(what + ": unknown dtype '" + dtype_it->get<std::string>() + "'");
    std::uint64_t numel = 1;
    for (const auto& d : *shape_it) {
      const std::uint64_t dim = json_unsigned(d, what, "a shape entry");
      if (dim > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
        fail(what + ": shape entry too large");
      if (__builtin_mul_overflow(numel, dim, &numel)) fail(what + ": shape overflows");
      e.view.shape.push_back(static_cast<std::int64_t>(dim));
    }
    std::uint64_t nbytes = 0;
    if (__builtin_mul_overflow(numel, static_cast<std::uint64_t>(dtype_size(e.view.dtype)), &nbytes))
      fail(what + ": byte size overflows");
    e.begin = json_unsigned((*offsets_it)[0], what, "data_offsets[0]");
    e.end = json_unsigned((*offsets_it)[1], what, "data_offsets[1]");
    if (e.end < e.begin) fail(what + ": data_offsets end before begin");
    if (e.end > data_size)
      fail(what + ": data_offsets [" + std::to_string(e.begin) + ", " + std::to_string(e.end) +
           ") outside the data buffer of " + std::to_string(data_size) + " bytes (truncated file?)");
    if (e.end - e.begin != nbytes)
      fail(what + ": shape and dtype need " + std::to_string(nbytes) + " bytes but data_offsets span " +
           std::to_string(e.end - e.begin));
    e.view.nbytes = static_cast<std::size_t>(nbytes);
    entries.push_back(std::move(e));
  }

  // The data buffer must be tiled exactly: every byte belongs to one tensor.
  std::stable_sort(entries.begin(), entries.end(), [](const ParsedEntry& a, const ParsedEntry& b) {
    return a.begin != b.begin ? a.begin < b.begin : a.end < b.end;
  });
  std::uint64_t cursor = 0;
  for (const auto& e : entries) {
    if (e.begin < cursor) fail(where + ": tensor '" + e.view.name + "' overlaps the previous tensor");
    if (e.begin > cursor)
      fail(where + ": hole of " + std::to_string(e.begin - cursor) + " bytes before tensor '" + e.view.name + "'");
    cursor = e.end;
  }
  if (cursor != data_size)
    fail(where + ": " + std::to_string(data_size - cursor) + " bytes after the last tensor are not described");
  return {std::move(entries), std::move(metadata)};
}

void check_header_bounds(std::uint64_t header_len, std::size_t file_size, const std::string& where) {
  if (header_len > kMaxHeaderBytes)
    fail(where + ": safetensors header length " + std::to_string(header_len) + " exceeds 100 MB");
  if (header_len > file_size - 8)
    fail(where + ": safetensors header length " + std::to_string(header_len) + " runs past the end of the " +
         std::to_string(file_size) + "-byte file (truncated?)");
}

std::vector<std::int64_t> checked_shape(const std::string& name, const std::vector<std::int64_t>& shape,
                                        std::size_t elem_size, std::size_t nbytes) {
  std::uint64_t numel = 1;
  for (auto d : shape) {
    if (d < 0) fail("safetensors writer: tensor '" + name + "' has a negative dimension");
    if (__builtin_mul_overflow(numel, static_cast<std::uint64_t>(d), &numel))
      fail("safetensors writer: tensor '" + name + "' shape overflows");
  }
  if (numel * elem_size != nbytes)
    fail("safetensors writer: tensor '" + name + "' has " + std::to_string(nbytes) + " bytes, shape needs " +
         std::to_string(numel * elem_size));
  return shape;
}

}  // namespace

const char* dtype_name(DType d) {
  for (const auto& info : kDTypes)
    if (info.dtype == d) return info.name;
  return "?";
}

std::size_t dtype_size(DType d) {
  for (const auto& info : kDTypes)
    if (info.dtype == d) return info.size;
  return 0;
}

std::int64_t TensorView::numel() const {
  std::int64_t n = 1;
  for (auto d : shape) n *= d;
  return n;
}

std::vector<float> TensorView::to_f32() const {
  std::vector<float> out(static_cast<std::size_t>(numel()));
  for_each_element(*this, [&](std::int64_t i, auto v) { out[i] = static_cast<float>(v); });
  return out;
}

std::vector<double> TensorView::to_f64() const {
  std::vector<double> out(static_cast<std::size_t>(numel()));
  for_each_element(*this, [&](std::int64_t i, auto v) { out[i] = static_cast<double>(v); });
  return out;
}

std::vector<std::int64_t> TensorView::to_i64() const {
  std::vector<std::int64_t> out(static_cast<std::size_t>(numel()));
  for_each_element(*this, [&](std::int64_t i, auto v) {
    using V = decltype(v);
    if constexpr (std::is_floating_point_v<V>) {
      // Integer tensors stored as floats are accepted only when every value is exact.
      const double d = static_cast<double>(v);
      if (!std::isfinite(d) || d != std::floor(d) || std::fabs(d) > 9.0e18)
        fail("tensor '" + name + "': " + dtype_name(dtype) + " value " + std::to_string(d) +
             " is not an integer");
      out[i] = static_cast<std::int64_t>(d);
    } else {
      out[i] = static_cast<std::int64_t>(v);
    }
  });
  return out;
}

void validate_safetensors_header(const std::string& json_text, std::size_t data_size) {
  if (json_text.size() > kMaxHeaderBytes) fail("safetensors: header exceeds 100 MB");
  parse_header(json_text.data(), json_text.size(), data_size, "safetensors");
}

SafetensorsContents parse_safetensors(const std::uint8_t* bytes, std::size_t size, const std::string& what) {
  if (size < 8) fail(what + ": too short for a safetensors file (" + std::to_string(size) + " bytes)");
  const std::uint64_t header_len = read_le_u64(bytes);
  check_header_bounds(header_len, size, what);
  const std::uint8_t* data = bytes + 8 + header_len;
  const std::size_t data_size = size - 8 - static_cast<std::size_t>(header_len);
  auto parsed = parse_header(reinterpret_cast<const char*>(bytes + 8), static_cast<std::size_t>(header_len),
                             data_size, what);
  SafetensorsContents out;
  out.metadata = std::move(parsed.second);
  for (auto& e : parsed.first) {
    e.view.data = data + e.begin;
    out.tensors.push_back(std::move(e.view));
  }
  return out;
}

std::shared_ptr<SafetensorsFile> SafetensorsFile::open(const std::string& path) {
  require_regular_file(path);
  std::shared_ptr<SafetensorsFile> file(new SafetensorsFile());
  file->path_ = path;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail_file(path, std::string("cannot open: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    fail_file(path, std::string("cannot stat: ") + std::strerror(err));
  }
  const std::size_t size = static_cast<std::size_t>(st.st_size);
  if (size < 8) {
    ::close(fd);
    fail_file(path, "too short for a safetensors file (" + std::to_string(size) + " bytes)");
  }
  void* map = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
  const int map_err = errno;
  ::close(fd);  // the mapping keeps the file alive
  if (map == MAP_FAILED) fail_file(path, std::string("cannot map: ") + std::strerror(map_err));
  file->map_ = map;  // owned from here: the destructor unmaps even if parsing throws
  file->map_size_ = size;
  auto contents = parse_safetensors(static_cast<const std::uint8_t*>(map), size, path);
  file->tensors_ = std::move(contents.tensors);
  file->metadata_ = std::move(contents.metadata);
  for (std::size_t i = 0; i < file->tensors_.size(); ++i) file->index_[file->tensors_[i].name] = i;
  return file;
}

SafetensorsFile::~SafetensorsFile() {
  if (map_) ::munmap(map_, map_size_);
}

const TensorView* SafetensorsFile::find(const std::string& name) const {
  const auto it = index_.find(name);
  return it == index_.end() ? nullptr : &tensors_[it->second];
}

const TensorView& SafetensorsFile::get(const std::string& name) const {
  const TensorView* t = find(name);
  if (!t) fail_file(path_, "no tensor named '" + name + "'");
  return *t;
}

void SafetensorsWriter::add(const std::string& name, DType dtype, const std::vector<std::int64_t>& shape,
                            const void* data, std::size_t nbytes) {
  add_view(name, dtype, shape, data, nbytes);
  Entry& e = entries_[name];
  const auto* p = static_cast<const std::uint8_t*>(data);
  e.owned.assign(p, p + nbytes);
  e.data = nullptr;  // write() reads `owned` (a copied writer stays valid)
}

void SafetensorsWriter::add_view(const std::string& name, DType dtype, const std::vector<std::int64_t>& shape,
                                 const void* data, std::size_t nbytes) {
  if (name.empty() || name == "__metadata__") fail("safetensors writer: invalid tensor name '" + name + "'");
  Entry e;
  e.dtype = dtype;
  e.shape = checked_shape(name, shape, dtype_size(dtype), nbytes);
  e.data = static_cast<const std::uint8_t*>(data);
  e.nbytes = nbytes;
  entries_[name] = std::move(e);
}

void SafetensorsWriter::add_f32(const std::string& name, const std::vector<std::int64_t>& shape,
                                const std::vector<float>& values) {
  add(name, DType::F32, shape, values.data(), values.size() * sizeof(float));
}

void SafetensorsWriter::add_i64(const std::string& name, const std::vector<std::int64_t>& shape,
                                const std::vector<std::int64_t>& values) {
  add(name, DType::I64, shape, values.data(), values.size() * sizeof(std::int64_t));
}

void SafetensorsWriter::add_u8(const std::string& name, const std::vector<std::int64_t>& shape,
                               const std::vector<std::uint8_t>& values) {
  add(name, DType::U8, shape, values.data(), values.size());
}

void SafetensorsWriter::write(const std::string& path) const {
  // Built by hand (metadata first, then tensors by name, as the Python writer lays it out);
  // nlohmann only escapes the strings.
  std::string header = "{";
  bool first = true;
  if (!metadata_.empty()) {
    header += "\"__metadata__\":" + json(metadata_).dump();
    first = false;
  }
  std::uint64_t offset = 0;
  for (const auto& [name, e] : entries_) {
    if (!first) header += ",";
    first = false;
    json shape = json::array();
    for (auto d : e.shape) shape.push_back(d);
    header += json(name).dump() + ":{\"dtype\":\"" + dtype_name(e.dtype) + "\",\"shape\":" + shape.dump() +
              ",\"data_offsets\":[" + std::to_string(offset) + "," + std::to_string(offset + e.nbytes) +
              "]}";
    offset += e.nbytes;
  }
  header += "}";
  while (header.size() % 8 != 0) header += ' ';

  std::uint8_t length[8];
  const std::uint64_t n = header.size();
  for (int i = 0; i < 8; ++i) length[i] = static_cast<std::uint8_t>(n >> (8 * i));
  write_atomically(path, [&](const std::filesystem::path& tmp) {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) fail_file(path, std::string("cannot write: ") + std::strerror(errno));
    bool ok = std::fwrite(length, 1, 8, f) == 8 && std::fwrite(header.data(), 1, header.size(), f) == header.size();
    for (const auto& entry : entries_) {
      const Entry& e = entry.second;
      const std::uint8_t* bytes = e.data ? e.data : e.owned.data();
      ok = ok && (e.nbytes == 0 || std::fwrite(bytes, 1, e.nbytes, f) == e.nbytes);
    }
    const bool closed = std::fclose(f) == 0;
    if (!ok || !closed) fail_file(path, "write failed (disk full?)");
  });
}

}  // namespace texture
