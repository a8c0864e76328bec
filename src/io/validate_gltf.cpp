// The glTF and GLB pre-check (io/mesh_validate.h): GLB containers (version 2 chunks, version 1
// bodies), then the JSON's buffers, views, accessors, index values, images and URIs (kept inside
// the model's folder), Draco data decoded against its accessors; glTF 1.0 in the 2.0 layout
// (io/gltf1_layout.h).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>
#ifdef TEXTURE_HAVE_DRACO
#include <draco/compression/decode.h>
#endif

#include "core/error.h"
#include "core/file_util.h"
#include "io/gltf1_layout.h"
#include "io/mesh_validate.h"

namespace fs = std::filesystem;

namespace texture {

using Bytes = std::vector<std::uint8_t>;

namespace {

std::uint32_t read_u32(const Bytes& b, size_t at) {
  std::uint32_t v;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}

// Rapidjson inside assimp parses recursively: deep nesting must not reach it.
void check_json_depth(const std::string& path, const std::string& text) {
  int depth = 0;
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '{' || c == '[') {
      if (++depth > 64) fail_file(path, "glTF JSON is nested too deeply");
    } else if (c == '}' || c == ']') {
      --depth;
    }
  }
}

// glTF URIs are percent-encoded; assimp may decode them, so containment is judged on both.
std::string percent_decoded(const std::string& uri) {
  auto hex = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  std::string out;
  for (size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%' && i + 2 < uri.size() && hex(uri[i + 1]) >= 0 && hex(uri[i + 2]) >= 0) {
      out.push_back(static_cast<char>(hex(uri[i + 1]) * 16 + hex(uri[i + 2])));
      i += 2;
    } else {
      out.push_back(uri[i]);
    }
  }
  return out;
}

bool is_inside(const fs::path& dir, const fs::path& file) {
  auto d = dir.begin();
  auto f = file.begin();
  for (; d != dir.end(); ++d, ++f) {
    if (d->empty() && std::next(d) == dir.end()) break;  // a trailing separator
    if (f == file.end() || *d != *f) return false;
  }
  return true;
}

// The file an external glTF URI names, refused (one line) when it would read outside the
// model's folder: an absolute path, a `file:` URI, `..` or a link that leads out. A hostile
// file could otherwise read any file on the machine into memory (and into an exported atlas).
fs::path external_gltf_file(const std::string& path, const std::string& base_dir, const std::string& uri,
                            const std::string& what, const MeshCheckOptions& options) {
  const fs::path file = fs::path(base_dir) / uri;
  if (options.allow_external_files) return file;
  const std::string hint = " (pass --allow-external-files to read it anyway)";
  for (std::string u : {uri, percent_decoded(uri)}) {
    std::replace(u.begin(), u.end(), '\\', '/');
    std::string lower = u.substr(0, 5);
    std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
    if (lower == "file:") fail_file(path, what + " is a file: URI '" + uri + "'" + hint);
    const bool drive = u.size() >= 2 && std::isalpha(static_cast<unsigned char>(u[0])) && u[1] == ':';
    if (u.empty() || u[0] == '/' || drive) fail_file(path, what + " names an absolute path '" + uri + "'" + hint);
    const fs::path base = base_dir.empty() ? fs::path(".") : fs::path(base_dir);
    std::error_code dir_ec, target_ec;
    const fs::path dir = fs::weakly_canonical(base, dir_ec);
    const fs::path target = fs::weakly_canonical(base / u, target_ec);
    if (dir_ec || target_ec || !is_inside(dir, target))
      fail_file(path, what + " '" + uri + "' is outside the model's folder" + hint);
  }
  return file;
}

class GltfChecker {
 public:
  // `root` is glTF 2.0, or 1.0 translated to the 2.0 layout (`from_gltf1`). `short_bin`: the GLB
  // ends before the length its header declares, so `bin` holds only the bytes present.
  GltfChecker(const std::string& path, const nlohmann::json& root, const std::string& base_dir, const Bytes* bin,
              const MeshCheckOptions& options, MeshNotes* notes, bool from_gltf1, bool short_bin = false)
      : path_(path),
        root_(root),
        base_dir_(base_dir),
        bin_(bin),
        options_(options),
        notes_(notes),
        from_gltf1_(from_gltf1),
        short_bin_(short_bin) {}

  void run() {
    if (!root_.is_object()) fail_file(path_, "glTF JSON is not an object");
    check_required_extensions();
    find_draco_accessors();
    check_buffers();
    check_buffer_views();
    check_accessors();
    check_images_textures_materials();
    check_meshes();
    check_nodes_scenes();
    check_skins_animations();
  }

 private:
  const nlohmann::json* member(const char* key, const nlohmann::json& obj) const {
    if (!obj.is_object()) return nullptr;
    auto it = obj.find(key);
    return it == obj.end() ? nullptr : &*it;
  }
  const nlohmann::json& array(const nlohmann::json& j, const std::string& what) const {
    if (!j.is_array()) fail_file(path_, "glTF " + what + " is not an array");
    return j;
  }
  size_t count(const char* key) const {
    const auto* j = member(key, root_);
    if (!j) return 0;
    return array(*j, key).size();
  }
  const nlohmann::json& item(const char* key, size_t i) const { return (*member(key, root_))[i]; }
  std::uint64_t uint(const nlohmann::json& obj, const char* key, std::uint64_t fallback, const std::string& what,
                     bool required = false) const {
    const auto* j = member(key, obj);
    if (!j) {
      if (required) fail_file(path_, what + " has no " + key);
      return fallback;
    }
    if (!j->is_number_unsigned() && !(j->is_number_integer() && j->get<long long>() >= 0))
      fail_file(path_, what + "." + key + " is not a non-negative integer");
    return j->get<std::uint64_t>();
  }
  // An index property (`key`) of `obj` that must point into the top-level array `into`.
  bool index(const nlohmann::json& obj, const char* key, const char* into, const std::string& what, size_t& out,
             bool required = false) const {
    const auto* j = member(key, obj);
    if (!j) {
      if (required) fail_file(path_, what + " has no " + key);
      return false;
    }
    out = check_index(*j, into, what + "." + key);
    return true;
  }
  size_t check_index(const nlohmann::json& j, const char* into, const std::string& what) const {
    if (!j.is_number_integer() || j.get<long long>() < 0 || static_cast<size_t>(j.get<long long>()) >= count(into))
      fail_file(path_, what + " refers to a missing " + std::string(into) + " entry");
    return static_cast<size_t>(j.get<long long>());
  }
  static std::string name(const char* kind, size_t i) { return std::string(kind) + "[" + std::to_string(i) + "]"; }

  // Assimp ignores extensionsRequired altogether. Those that only concern shading are read
  // safely (the geometry is right) and are ignored with a note; Draco is decoded by assimp and
  // checked here; any other (EXT_meshopt_compression, KHR_mesh_quantization, ...) changes what
  // the buffers mean, so assimp would read wrong geometry: refused.
  void check_required_extensions() {
    const auto* required = member("extensionsRequired", root_);
    if (!required) return;
    std::vector<std::string> ignored;
    for (const auto& e : array(*required, "extensionsRequired")) {
      const std::string name = e.is_string() ? e.get<std::string>() : "?";
      const bool shading = name.rfind("KHR_materials_", 0) == 0 || name == "KHR_techniques_webgl" ||
                           name == "KHR_technique_webgl" || name == "KHR_texture_transform" ||
                           name == "KHR_lights_punctual";
      if (shading)
        ignored.push_back(name);
      else if (name != "KHR_draco_mesh_compression")  // decoded by assimp, checked in check_draco
        fail_file(path_, "required glTF extension " + name + " is not supported (it changes the geometry or textures)");
    }
    if (!ignored.empty() && notes_) {
      std::string list;
      for (const auto& n : ignored) list += (list.empty() ? "" : ", ") + n;
      notes_->push_back(path_ + ": ignored required glTF extension" + (ignored.size() > 1 ? "s " : " ") + list +
                        " (shading only: the base colour is used)");
    }
  }

  static const nlohmann::json* draco_extension(const nlohmann::json& prim) {
    if (!prim.is_object()) return nullptr;
    auto ext = prim.find("extensions");
    if (ext == prim.end() || !ext->is_object()) return nullptr;
    auto d = ext->find("KHR_draco_mesh_compression");
    return d == ext->end() ? nullptr : &*d;
  }

  // Accessors of Draco-compressed primitives carry no bufferView: assimp fills them by decoding.
  void find_draco_accessors() {
    for (size_t i = 0; i < count("meshes"); ++i) {
      const auto* prims = member("primitives", item("meshes", i));
      if (!prims || !prims->is_array()) continue;
      for (const auto& prim : *prims) {
        if (!draco_extension(prim)) continue;
        if (const auto* attributes = member("attributes", prim); attributes && attributes->is_object())
          for (const auto& a : *attributes)
            if (a.is_number_unsigned()) decoded_accessors_.insert(a.get<std::uint64_t>());
        if (const auto* ind = member("indices", prim); ind && ind->is_number_unsigned())
          decoded_accessors_.insert(ind->get<std::uint64_t>());
      }
    }
  }

  void check_buffers() {
    for (size_t i = 0; i < count("buffers"); ++i) {
      const auto& b = item("buffers", i);
      const std::string what = name("buffers", i);
      const std::uint64_t length = uint(b, "byteLength", 0, what, true);
      buffer_lengths_.push_back(length);
      const auto* uri = member("uri", b);
      std::uint64_t available = 0;
      if (!uri) {
        if (!bin_ || (i != 0 && !from_gltf1_)) fail_file(path_, what + " has no uri and there is no GLB binary chunk");
        // A short GLB's body may declare more than is there: what is used must lie inside it.
        available = short_bin_ ? length : bin_->size();
      } else {
        if (!uri->is_string()) fail_file(path_, what + ".uri is not a string");
        const std::string u = uri->get<std::string>();
        if (u.rfind("data:", 0) == 0) {
          const size_t comma = u.find(',');
          if (comma == std::string::npos || u.find(";base64") > comma)
            fail_file(path_, what + " has a data URI that is not base64");
          available = (u.size() - comma - 1) / 4 * 3;  // an upper bound is enough here
        } else {
          const fs::path file = external_gltf_file(path_, base_dir_, u, what, options_);
          std::error_code ec;
          if (!fs::is_regular_file(file, ec)) fail_file(path_, what + " refers to a missing file " + file.string());
          available = fs::file_size(file, ec);
          if (ec) fail_file(path_, what + ": cannot read the size of " + file.string() + ": " + ec.message());
        }
      }
      if (length > available)
        fail_file(path_, what + ".byteLength " + std::to_string(length) + " exceeds its data (" +
                             std::to_string(available) + " bytes)");
    }
  }

  void check_buffer_views() {
    for (size_t i = 0; i < count("bufferViews"); ++i) {
      const auto& v = item("bufferViews", i);
      const std::string what = name("bufferViews", i);
      size_t buffer = 0;
      index(v, "buffer", "buffers", what, buffer, true);
      const std::uint64_t offset = uint(v, "byteOffset", 0, what);
      const std::uint64_t length = uint(v, "byteLength", 0, what, true);
      const std::uint64_t stride = uint(v, "byteStride", 0, what);
      // glTF 1.0 keeps strides on accessors (any 0..255); they arrive here on views of their own.
      if (member("byteStride", v) && !from_gltf1_ && (stride < 4 || stride > 252))
        fail_file(path_, what + ".byteStride must be in 4..252");
      if (offset > buffer_lengths_[buffer] || length > buffer_lengths_[buffer] - offset)
        fail_file(path_, what + " reads past the end of its buffer");
      views_.push_back({buffer, offset, length, stride});
    }
  }

  // In a short GLB, bytes [begin, end) of view `view` must be in the file.
  void require_present(size_t view, std::uint64_t begin, double end, const std::string& what) const {
    const View& v = views_[view];
    if (!short_bin_ || member("uri", item("buffers", v.buffer))) return;
    if (static_cast<double>(v.offset) + end > static_cast<double>(bin_->size()))
      fail_file(path_, "truncated: " + what + " lies past the end of the file (GLB body bytes " +
                           std::to_string(v.offset + begin) + ".." +
                           std::to_string(static_cast<long long>(static_cast<double>(v.offset) + end)) + ", of which " +
                           std::to_string(bin_->size()) + " are present)");
  }

  struct View {
    size_t buffer;
    std::uint64_t offset, length, stride;
  };
  struct Accessor {
    std::uint64_t count = 0;
    int component_type = 0;
    std::string type;
    bool has_view = false;
    size_t view = 0;
    std::uint64_t offset = 0, element_size = 0, stride = 0;
  };

  static std::uint64_t component_size(long long t) {
    switch (t) {
      case 5120:
      case 5121: return 1;
      case 5122:
      case 5123: return 2;
      case 5125:
      case 5126: return 4;
      default: return 0;
    }
  }
  static std::uint64_t type_components(const std::string& t) {
    if (t == "SCALAR") return 1;
    if (t == "VEC2") return 2;
    if (t == "VEC3") return 3;
    if (t == "VEC4" || t == "MAT2") return 4;
    if (t == "MAT3") return 9;
    if (t == "MAT4") return 16;
    return 0;
  }

  // `count` elements of `element_size` bytes, `stride` apart, from `offset` into view `view`.
  void check_range(size_t view, std::uint64_t offset, std::uint64_t count, std::uint64_t element_size,
                   std::uint64_t stride, const std::string& what) const {
    const View& v = views_[view];
    if (count == 0) return;
    const double end = static_cast<double>(offset) + static_cast<double>(stride) * static_cast<double>(count - 1) +
                       static_cast<double>(element_size);
    if (end > static_cast<double>(v.length))
      fail_file(path_, what + " reads past the end of its bufferView (" + std::to_string(static_cast<long long>(end)) +
                           " > " + std::to_string(v.length) + " bytes)");
    require_present(view, offset, end, what);
  }

  void check_accessors() {
    for (size_t i = 0; i < count("accessors"); ++i) {
      const auto& a = item("accessors", i);
      const std::string what = name("accessors", i);
      Accessor acc;
      acc.count = uint(a, "count", 0, what, true);
      if (acc.count == 0) fail_file(path_, what + ".count is 0");
      if (acc.count > kMaxMeshElements) fail_file(path_, what + ".count is absurd");
      const auto* ct = member("componentType", a);
      const auto* type = member("type", a);
      if (!ct || !ct->is_number_integer() || component_size(ct->get<long long>()) == 0)
        fail_file(path_, what + " has an invalid componentType");
      if (!type || !type->is_string() || type_components(type->get<std::string>()) == 0)
        fail_file(path_, what + " has an invalid type");
      acc.component_type = static_cast<int>(ct->get<long long>());
      acc.type = type->get<std::string>();
      acc.element_size = component_size(acc.component_type) * type_components(acc.type);
      acc.offset = uint(a, "byteOffset", 0, what);
      acc.has_view = index(a, "bufferView", "bufferViews", what, acc.view);
      if (acc.has_view) {
        const View& v = views_[acc.view];
        acc.stride = v.stride ? v.stride : acc.element_size;
        check_range(acc.view, acc.offset, acc.count, acc.element_size, acc.stride, what);
      } else if (!member("sparse", a) && !decoded_accessors_.count(i)) {
        fail_file(path_, what + " has neither a bufferView nor sparse data");
      }
      if (const auto* sparse = member("sparse", a)) {
        const std::uint64_t n = uint(*sparse, "count", 0, what + ".sparse", true);
        if (n == 0 || n > acc.count) fail_file(path_, what + ".sparse.count is out of range");
        const auto* idx = member("indices", *sparse);
        const auto* val = member("values", *sparse);
        if (!idx || !val) fail_file(path_, what + ".sparse needs indices and values");
        size_t iv = 0, vv = 0;
        index(*idx, "bufferView", "bufferViews", what + ".sparse.indices", iv, true);
        index(*val, "bufferView", "bufferViews", what + ".sparse.values", vv, true);
        const auto* ict = member("componentType", *idx);
        if (!ict || !ict->is_number_integer() ||
            (ict->get<long long>() != 5121 && ict->get<long long>() != 5123 && ict->get<long long>() != 5125))
          fail_file(path_, what + ".sparse.indices has an invalid componentType");
        const std::uint64_t isz = component_size(ict->get<long long>());
        check_range(iv, uint(*idx, "byteOffset", 0, what), n, isz, isz, what + ".sparse.indices");
        check_range(vv, uint(*val, "byteOffset", 0, what), n, acc.element_size, acc.element_size,
                    what + ".sparse.values");
        // Sparse indices must stay below count; reading them needs the buffer.
        Accessor sparse_idx;
        sparse_idx.count = n;
        sparse_idx.component_type = static_cast<int>(ict->get<long long>());
        sparse_idx.has_view = true;
        sparse_idx.view = iv;
        sparse_idx.offset = uint(*idx, "byteOffset", 0, what);
        sparse_idx.element_size = sparse_idx.stride = isz;
        check_index_values(sparse_idx, acc.count, what + ".sparse.indices");
      }
      accessors_.push_back(acc);
    }
  }

  void check_images_textures_materials() {
    for (size_t i = 0; i < count("images"); ++i) {
      const auto& im = item("images", i);
      size_t view = 0;
      const bool has_view = index(im, "bufferView", "bufferViews", name("images", i), view);
      if (has_view) require_present(view, 0, static_cast<double>(views_[view].length), name("images", i));
      const auto* uri = member("uri", im);
      if (!has_view && (!uri || !uri->is_string()))
        fail_file(path_, name("images", i) + " has neither uri nor bufferView");
      if (uri && uri->is_string() && uri->get<std::string>().rfind("data:", 0) != 0)
        external_gltf_file(path_, base_dir_, uri->get<std::string>(), name("images", i), options_);
      // assimp 5.2 takes the file extension of an embedded image from what follows the '/'
      // of its mimeType without checking there is one (a read of address 1: found by the
      // fuzzer). The spec requires mimeType with a bufferView, and it names an image type.
      const auto* mime = member("mimeType", im);
      if ((has_view || mime) &&
          (!mime || !mime->is_string() || mime->get<std::string>().find('/') == std::string::npos))
        fail_file(path_, name("images", i) + " needs a mimeType such as image/png");
    }
    for (size_t i = 0; i < count("textures"); ++i) {
      size_t s = 0;
      index(item("textures", i), "source", "images", name("textures", i), s);
      index(item("textures", i), "sampler", "samplers", name("textures", i), s);
    }
    for (size_t i = 0; i < count("materials"); ++i) {
      const auto& m = item("materials", i);
      const std::string what = name("materials", i);
      auto texture_info = [&](const nlohmann::json* info, const std::string& sub) {
        if (!info) return;
        size_t t = 0;
        index(*info, "index", "textures", what + "." + sub, t, true);
        if (uint(*info, "texCoord", 0, what + "." + sub) > 7)
          fail_file(path_, what + "." + sub + ".texCoord is out of range");
      };
      if (const auto* pbr = member("pbrMetallicRoughness", m)) {
        texture_info(member("baseColorTexture", *pbr), "baseColorTexture");
        texture_info(member("metallicRoughnessTexture", *pbr), "metallicRoughnessTexture");
      }
      texture_info(member("normalTexture", m), "normalTexture");
      texture_info(member("occlusionTexture", m), "occlusionTexture");
      texture_info(member("emissiveTexture", m), "emissiveTexture");
    }
  }

  // Reads every value of an unsigned integer accessor and checks it is below `limit`.
  void check_index_values(const Accessor& acc, std::uint64_t limit, const std::string& what) {
    if (!acc.has_view) return;
    const Bytes& data = buffer_bytes(views_[acc.view].buffer);
    const std::uint64_t base = views_[acc.view].offset + acc.offset;
    const std::uint64_t size = component_size(acc.component_type);
    for (std::uint64_t k = 0; k < acc.count; ++k) {
      const std::uint64_t at = base + k * acc.stride;
      if (at + size > data.size()) fail_file(path_, what + " reads past the end of its buffer");
      std::uint64_t v = 0;
      if (size == 1) v = data[at];
      if (size == 2) {
        std::uint16_t x;
        std::memcpy(&x, data.data() + at, 2);
        v = x;
      }
      if (size == 4) {
        std::uint32_t x;
        std::memcpy(&x, data.data() + at, 4);
        v = x;
      }
      if (v >= limit)
        fail_file(path_,
                  what + ": index " + std::to_string(v) + " is out of range (" + std::to_string(limit) + " vertices)");
    }
  }

  // The bytes of buffer `i` (GLB chunk, data URI or external file), loaded once.
  const Bytes& buffer_bytes(size_t i) {
    auto it = loaded_.find(i);
    if (it != loaded_.end()) return it->second;
    const auto& b = item("buffers", i);
    const auto* uri = member("uri", b);
    Bytes data;
    if (!uri) {
      data = *bin_;
    } else {
      const std::string u = uri->get<std::string>();
      if (u.rfind("data:", 0) == 0)
        data = decode_base64(u.substr(u.find(',') + 1), name("buffers", i));
      else
        data = read_file_bytes(external_gltf_file(path_, base_dir_, u, name("buffers", i), options_));
    }
    return loaded_.emplace(i, std::move(data)).first->second;
  }

  Bytes decode_base64(const std::string& text, const std::string& what) const {
    auto value = [](char c) -> int {
      if (c >= 'A' && c <= 'Z') return c - 'A';
      if (c >= 'a' && c <= 'z') return c - 'a' + 26;
      if (c >= '0' && c <= '9') return c - '0' + 52;
      if (c == '+' || c == '-') return 62;
      if (c == '/' || c == '_') return 63;
      return -1;
    };
    Bytes out;
    out.reserve(text.size() / 4 * 3);
    unsigned acc = 0;
    int bits = 0;
    for (char c : text) {
      if (c == '=') break;
      const int v = value(c);
      if (v < 0) fail_file(path_, what + " has invalid base64 data");
      acc = (acc << 6) | static_cast<unsigned>(v);
      bits += 6;
      if (bits >= 8) {
        bits -= 8;
        out.push_back(static_cast<std::uint8_t>((acc >> bits) & 0xFF));
      }
    }
    return out;
  }

  void check_attribute_map(const nlohmann::json& attributes, const std::string& what, std::uint64_t& vertices) {
    if (!attributes.is_object()) fail_file(path_, what + " is not an object");
    for (auto it = attributes.begin(); it != attributes.end(); ++it) {
      const size_t a = check_index(it.value(), "accessors", what + "." + it.key());
      const std::uint64_t n = accessors_[a].count;
      if (vertices == 0) vertices = n;
      if (n != vertices)
        fail_file(path_, what + "." + it.key() + " has " + std::to_string(n) + " elements, expected " +
                             std::to_string(vertices));
      if ((it.key() == "POSITION" || it.key() == "NORMAL") &&
          (accessors_[a].type != "VEC3" || accessors_[a].component_type != 5126))
        fail_file(path_, what + "." + it.key() + " must be a float VEC3 accessor");
    }
  }

  void check_meshes() {
    for (size_t i = 0; i < count("meshes"); ++i) {
      const auto* prims = member("primitives", item("meshes", i));
      const std::string mesh_what = name("meshes", i);
      if (!prims) fail_file(path_, mesh_what + " has no primitives");
      const auto& list = array(*prims, mesh_what + ".primitives");
      for (size_t p = 0; p < list.size(); ++p) {
        const auto& prim = list[p];
        const std::string what = mesh_what + ".primitives[" + std::to_string(p) + "]";
        const auto* attributes = member("attributes", prim);
        if (!attributes || !member("POSITION", *attributes)) fail_file(path_, what + " has no POSITION attribute");
        std::uint64_t vertices = 0;
        check_attribute_map(*attributes, what + ".attributes", vertices);
        if (const auto* targets = member("targets", prim))
          for (const auto& t : array(*targets, what + ".targets")) check_attribute_map(t, what + ".targets", vertices);
        size_t m = 0;
        index(prim, "material", "materials", what, m);
        const std::uint64_t mode = uint(prim, "mode", 4, what);
        if (mode > 6) fail_file(path_, what + ".mode is invalid");
        size_t ind = 0;
        if (index(prim, "indices", "accessors", what, ind)) {
          const Accessor& acc = accessors_[ind];
          if (acc.type != "SCALAR" ||
              (acc.component_type != 5121 && acc.component_type != 5123 && acc.component_type != 5125))
            fail_file(path_, what + ".indices must be an unsigned integer SCALAR accessor");
          if (!acc.has_view && !draco_extension(prim)) fail_file(path_, what + ".indices has no bufferView");
          if (mode == 4 && acc.count % 3 != 0) fail_file(path_, what + ".indices count is not a multiple of 3");
          check_index_values(acc, vertices, what + ".indices");
        } else if (draco_extension(prim)) {
          // Without indices assimp reads a Draco primitive's faces wrongly (one triangle).
          fail_file(path_, what + " is Draco-compressed without indices");
        } else if (mode == 4 && vertices % 3 != 0) {
          fail_file(path_, what + ": POSITION count is not a multiple of 3");
        }
        if (const auto* draco = draco_extension(prim)) check_draco(*draco, prim, what);
      }
    }
  }

  // A Draco primitive: assimp decodes its bufferView and fills the accessors from it, trusting
  // their counts and types. The data is decoded here with the same library and compared, so a
  // mismatch (assimp would silently drop faces or misread attributes) is an error.
  void check_draco(const nlohmann::json& draco, const nlohmann::json& prim, const std::string& prim_what) {
    const std::string what = prim_what + ".extensions.KHR_draco_mesh_compression";
    size_t view = 0;
    index(draco, "bufferView", "bufferViews", what, view, true);
    const auto* ids = member("attributes", draco);
    if (!ids || !ids->is_object()) fail_file(path_, what + " has no attributes");
    const auto* attributes = member("attributes", prim);
    for (auto it = ids->begin(); it != ids->end(); ++it) {
      if (!it.value().is_number_unsigned())
        fail_file(path_, what + ".attributes." + it.key() + " is not a Draco attribute id");
      if (!member(it.key().c_str(), *attributes))
        fail_file(path_, what + ".attributes." + it.key() + " has no accessor in the primitive's attributes");
    }
#ifdef TEXTURE_HAVE_DRACO
    const View& v = views_[view];
    const Bytes& data = buffer_bytes(v.buffer);
    if (v.offset + v.length > data.size()) fail_file(path_, what + " reads past the end of its buffer");
    draco::DecoderBuffer buffer;
    buffer.Init(reinterpret_cast<const char*>(data.data() + v.offset), v.length);
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
    if (!decoded.ok())
      fail_file(path_, what + ": cannot decode the Draco data: " + decoded.status().error_msg_string());
    const draco::Mesh& mesh = *decoded.value();
    const Accessor& indices = accessors_[static_cast<size_t>(member("indices", prim)->get<std::uint64_t>())];
    if (indices.count != 3ull * mesh.num_faces())
      fail_file(path_, what + ": the indices accessor has " + std::to_string(indices.count) +
                           " elements but the Draco data " + std::to_string(3ull * mesh.num_faces()));
    for (auto it = ids->begin(); it != ids->end(); ++it) {
      const draco::PointAttribute* decoded_attribute = mesh.GetAttributeByUniqueId(it.value().get<std::uint32_t>());
      if (!decoded_attribute)
        fail_file(path_, what + ".attributes." + it.key() + " names a Draco attribute the data lacks");
      const Accessor& acc =
          accessors_[static_cast<size_t>(member(it.key().c_str(), *attributes)->get<std::uint64_t>())];
      if (acc.count != mesh.num_points() ||
          static_cast<std::uint64_t>(decoded_attribute->num_components()) != type_components(acc.type))
        fail_file(path_, what + ".attributes." + it.key() + ": the accessor (" + std::to_string(acc.count) + " " +
                             acc.type + ") does not match the Draco data (" + std::to_string(mesh.num_points()) +
                             " x " + std::to_string(decoded_attribute->num_components()) + ")");
    }
#else
    fail_file(path_, what + ": this build cannot check Draco data (rebuild with libdraco-dev installed)");
#endif
  }

  void check_nodes_scenes() {
    const size_t n = count("nodes");
    std::vector<int> parent(n, -1);
    for (size_t i = 0; i < n; ++i) {
      const auto& node = item("nodes", i);
      const std::string what = name("nodes", i);
      size_t x = 0;
      index(node, "mesh", "meshes", what, x);
      index(node, "skin", "skins", what, x);
      index(node, "camera", "cameras", what, x);
      if (const auto* children = member("children", node)) {
        for (const auto& c : array(*children, what + ".children")) {
          const size_t child = check_index(c, "nodes", what + ".children");
          if (parent[child] != -1 || child == i)
            fail_file(path_, name("nodes", child) + " has more than one parent or is its own child");
          parent[child] = static_cast<int>(i);
        }
      }
      for (const char* key : {"matrix", "translation", "rotation", "scale"})
        if (const auto* t = member(key, node))
          for (const auto& v : array(*t, what + "." + key))
            if (!v.is_number() || !std::isfinite(v.get<double>()))
              fail_file(path_, what + "." + key + " is not finite");
    }
    // With one parent each, a cycle is a walk up that never reaches a root; the depth of a node
    // is one more than its parent's, found by walking up to the first node of known depth.
    std::vector<std::uint64_t> depth(n, 0);  // 0: not known yet
    std::vector<size_t> chain;
    for (size_t i = 0; i < n; ++i) {
      chain.clear();
      size_t at = i;
      while (depth[at] == 0) {
        chain.push_back(at);
        if (chain.size() > n) fail_file(path_, "the node hierarchy has a cycle through " + name("nodes", i));
        if (parent[at] == -1) break;
        at = static_cast<size_t>(parent[at]);
      }
      std::uint64_t d = depth[at] == 0 ? 0 : depth[at];
      for (auto c = chain.rbegin(); c != chain.rend(); ++c) depth[*c] = ++d;
      if (depth[i] > kMaxGltfNodeDepth)
        fail_file(path_, "the node hierarchy is too deep (more than " + std::to_string(kMaxGltfNodeDepth) + " levels)");
    }
    for (size_t s = 0; s < count("scenes"); ++s)
      if (const auto* nodes = member("nodes", item("scenes", s)))
        for (const auto& v : array(*nodes, name("scenes", s) + ".nodes"))
          check_index(v, "nodes", name("scenes", s) + ".nodes");
    size_t scene = 0;
    index(root_, "scene", "scenes", "glTF", scene);
  }

  void check_skins_animations() {
    for (size_t i = 0; i < count("skins"); ++i) {
      const auto& skin = item("skins", i);
      size_t x = 0;
      index(skin, "inverseBindMatrices", "accessors", name("skins", i), x);
      index(skin, "skeleton", "nodes", name("skins", i), x);
      if (const auto* joints = member("joints", skin))
        for (const auto& j : array(*joints, name("skins", i) + ".joints"))
          check_index(j, "nodes", name("skins", i) + ".joints");
    }
    for (size_t i = 0; i < count("animations"); ++i) {
      const auto& anim = item("animations", i);
      const std::string what = name("animations", i);
      const auto* samplers = member("samplers", anim);
      const size_t ns = samplers ? array(*samplers, what + ".samplers").size() : 0;
      for (size_t s = 0; s < ns; ++s) {
        size_t x = 0;
        index((*samplers)[s], "input", "accessors", what + ".samplers", x, true);
        index((*samplers)[s], "output", "accessors", what + ".samplers", x, true);
      }
      if (const auto* channels = member("channels", anim)) {
        for (const auto& c : array(*channels, what + ".channels")) {
          if (uint(c, "sampler", 0, what + ".channels", true) >= ns)
            fail_file(path_, what + ".channels refers to a missing sampler");
          size_t x = 0;
          if (const auto* target = member("target", c)) index(*target, "node", "nodes", what + ".channels.target", x);
        }
      }
    }
  }

  const std::string& path_;
  const nlohmann::json& root_;
  std::string base_dir_;
  const Bytes* bin_;
  MeshCheckOptions options_;
  MeshNotes* notes_;
  bool from_gltf1_;
  bool short_bin_;
  std::set<std::uint64_t> decoded_accessors_;
  std::vector<std::uint64_t> buffer_lengths_;
  std::vector<View> views_;
  std::vector<Accessor> accessors_;
  std::map<size_t, Bytes> loaded_;
};

}  // namespace

namespace {

// `glb_body`: the JSON came from a GLB version 1, whose body is the buffer "binary_glTF";
// `short_body`: that body ends before the length the GLB header declares.
void check_gltf_text(const std::string& path, const std::string& json_text, const std::string& base_dir,
                     const Bytes* bin, const MeshCheckOptions& options, MeshNotes* notes, bool glb_body,
                     bool short_body = false) {
  check_json_depth(path, json_text);
  const nlohmann::json root = nlohmann::json::parse(json_text, nullptr, /*allow_exceptions=*/false);
  if (root.is_discarded()) fail_file(path, "invalid glTF JSON");
  if (!root.is_object()) fail_file(path, "glTF JSON is not an object");
  const auto asset = root.find("asset");
  const nlohmann::json* version =
      asset != root.end() && asset->is_object() && asset->contains("version") ? &(*asset)["version"] : nullptr;
  std::string v = version && version->is_string() ? version->get<std::string>() : "";
  // Early glTF 1.0 exporters (collada2gltf) wrote the version as the number 1.
  if (version && version->is_number() && version->get<double>() >= 1 && version->get<double>() < 2) v = "1.0";
  if (v.rfind("2", 0) == 0 && !glb_body) {
    GltfChecker(path, root, base_dir, bin, options, notes, false).run();
  } else if (v.rfind("1", 0) == 0) {
    const nlohmann::json as2 = gltf1_in_gltf2_layout(path, root, glb_body);
    GltfChecker(path, as2, base_dir, glb_body ? bin : nullptr, options, notes, true, short_body).run();
    if (notes && (root.contains("techniques") || root.contains("shaders") || root.contains("programs")))
      notes->push_back(path + ": ignored the glTF 1.0 techniques and shaders (the diffuse colour or texture is used)");
  } else {
    fail_file(path, glb_body ? "GLB version 1 holds a glTF " + (v.empty() ? std::string("?") : v) + " document, not 1.0"
                             : "not a glTF 1.0 or 2.0 file (asset.version must be \"2.x\" or \"1.x\")");
  }
}

// GLB version 1 (KHR_binary_glTF): magic, version, length, then the JSON length and format
// (0: JSON) and the body, which is the buffer "binary_glTF".
void prevalidate_glb1(const std::string& path, const Bytes& bytes, const MeshCheckOptions& options, MeshNotes* notes) {
  if (bytes.size() < 20) fail_file(path, "truncated: too short for a GLB version 1 header");
  const std::uint64_t declared = read_u32(bytes, 8), content = read_u32(bytes, 12);
  // Some files in circulation end before the length their header declares (Debian's
  // assimp-testmodels BoxTextured.glb lacks 33 bytes). Assimp reads them; they are read here
  // only when the JSON and every accessor and image lie inside the bytes present.
  const bool short_file = declared > bytes.size();
  const std::uint64_t length = short_file ? bytes.size() : declared;
  if (read_u32(bytes, 16) != 0)
    fail_file(path, "GLB version 1 content is not JSON (format " + std::to_string(read_u32(bytes, 16)) + ")");
  if (length < 20 || content > length - 20)
    fail_file(path, short_file
                        ? "truncated: GLB header length " + std::to_string(declared) + " exceeds the file size " +
                              std::to_string(bytes.size()) + " and the JSON runs past its end"
                        : "GLB version 1 JSON length " + std::to_string(content) + " runs past the end of the file");
  const std::string json(reinterpret_cast<const char*>(bytes.data()) + 20, content);
  const Bytes body(bytes.begin() + 20 + static_cast<std::ptrdiff_t>(content),
                   bytes.begin() + static_cast<std::ptrdiff_t>(length));
  check_gltf_text(path, json, fs::path(path).parent_path().string(), &body, options, notes, true, short_file);
  if (short_file && notes)
    notes->push_back(path + ": the GLB header declares " + std::to_string(declared) + " bytes but the file has " +
                     std::to_string(bytes.size()) + "; read, since every accessor and image lies inside it");
}

}  // namespace

Bytes padded_short_glb1(const Bytes& bytes) {
  if (bytes.size() < 20 || read_u32(bytes, 0) != 0x46546C67u || read_u32(bytes, 4) != 1) return {};
  const std::uint64_t declared = read_u32(bytes, 8);
  if (declared <= bytes.size()) return {};
  Bytes padded(bytes);
  padded.resize(declared, 0);
  return padded;
}

void prevalidate_gltf_json(const std::string& path, const std::string& json_text, const std::string& base_dir,
                           const Bytes* bin, const MeshCheckOptions& options, MeshNotes* notes) {
  check_gltf_text(path, json_text, base_dir, bin, options, notes, false);
}

void prevalidate_glb(const std::string& path, const Bytes& bytes, const MeshCheckOptions& options, MeshNotes* notes) {
  if (bytes.size() < 12) fail_file(path, "truncated: too short for a GLB header");
  if (read_u32(bytes, 0) != 0x46546C67u) fail_file(path, "not a GLB file (bad magic)");
  if (read_u32(bytes, 4) == 1) return prevalidate_glb1(path, bytes, options, notes);
  if (read_u32(bytes, 4) != 2) fail_file(path, "unsupported GLB version " + std::to_string(read_u32(bytes, 4)));
  const std::uint64_t length = read_u32(bytes, 8);
  if (length > bytes.size())
    fail_file(path, "truncated: GLB header length " + std::to_string(length) + " exceeds the file size " +
                        std::to_string(bytes.size()));
  std::string json;
  Bytes bin;
  bool have_json = false, have_bin = false;
  std::uint64_t at = 12;
  while (at < length) {
    if (length - at < 8) fail_file(path, "truncated GLB chunk header");
    const std::uint64_t chunk = read_u32(bytes, at);
    const std::uint32_t type = read_u32(bytes, at + 4);
    if (chunk > length - at - 8)
      fail_file(path, "GLB chunk length " + std::to_string(chunk) + " runs past the end of the file");
    const auto* data = bytes.data() + at + 8;
    if (!have_json) {
      if (type != 0x4E4F534Au) fail_file(path, "the first GLB chunk is not JSON");
      json.assign(reinterpret_cast<const char*>(data), chunk);
      have_json = true;
    } else if (type == 0x004E4942u) {
      if (have_bin) fail_file(path, "GLB has more than one BIN chunk");
      bin.assign(data, data + chunk);
      have_bin = true;
    }
    at += 8 + chunk;
  }
  if (!have_json) fail_file(path, "GLB has no JSON chunk");
  prevalidate_gltf_json(path, json, fs::path(path).parent_path().string(), have_bin ? &bin : nullptr, options, notes);
}

}  // namespace texture
