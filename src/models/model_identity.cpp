#include "models/model_identity.h"

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/content_hash.h"
#include "core/error.h"
#include "core/file_util.h"
#include "models/model_folder.h"

namespace fs = std::filesystem;

namespace texture::models {
namespace {

constexpr std::uint64_t kDataSample = 64 * 1024;

void feed_safetensors(Fnv1a64& h, const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) fail_file(file.string(), "cannot be read");
  unsigned char len_bytes[8] = {};
  in.read(reinterpret_cast<char*>(len_bytes), 8);
  if (in.gcount() != 8) fail_file(file.string(), "too short for a safetensors file");
  std::uint64_t header_len = 0;
  for (int i = 7; i >= 0; --i) header_len = (header_len << 8) | len_bytes[i];
  std::error_code ec;
  const std::uint64_t size = fs::file_size(file, ec);
  if (ec || header_len > size - 8 || header_len > (100u << 20))
    fail_file(file.string(), "bad safetensors header length");
  h.feed(len_bytes, 8);
  std::vector<char> buffer(static_cast<std::size_t>(std::max<std::uint64_t>(header_len, kDataSample)));
  auto feed_range = [&](std::uint64_t offset, std::uint64_t n) {
    in.seekg(static_cast<std::streamoff>(offset));
    in.read(buffer.data(), static_cast<std::streamsize>(n));
    if (static_cast<std::uint64_t>(in.gcount()) != n) fail_file(file.string(), "truncated");
    h.feed(buffer.data(), static_cast<std::size_t>(n));
  };
  feed_range(8, header_len);
  const std::uint64_t data_begin = 8 + header_len, data_size = size - data_begin;
  feed_range(data_begin, std::min(kDataSample, data_size));
  if (data_size > kDataSample)
    feed_range(size - std::min(kDataSample, data_size - kDataSample), std::min(kDataSample, data_size - kDataSample));
}

std::string canonical(const std::string& path) {
  std::error_code ec;
  const fs::path p = fs::weakly_canonical(fs::absolute(path), ec);
  return ec ? path : p.string();
}

std::string describe(const ModelIdentity& m) {
  return "'" + m.spec + "'" + (m.folder.empty() || m.folder == m.spec ? "" : " (" + m.folder + ")");
}

}  // namespace

std::string model_weights_hash(const std::string& folder) {
  std::vector<std::pair<std::string, fs::path>> files;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(folder, fs::directory_options::follow_directory_symlink, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    const fs::path& p = it->path();
    if (p.extension() == ".safetensors" && fs::is_regular_file(p, ec))
      files.emplace_back(fs::relative(p, folder, ec).generic_string(), p);
  }
  if (ec) fail_file(folder, "cannot be listed: " + ec.message());
  if (files.empty()) fail_file(folder, "holds no .safetensors weights");
  std::sort(files.begin(), files.end());
  Fnv1a64 h;
  for (const auto& [name, path] : files) {
    h.feed(name);
    h.feed("\n", 1);
    feed_safetensors(h, path);
  }
  return h.hex();
}

ModelIdentity identify_model(const std::string& spec) {
  ModelIdentity m;
  m.spec = spec;
  m.folder = canonical(resolve_model_location(spec));
  m.weights_hash = model_weights_hash(m.folder);
  return m;
}

bool same_model(const ModelIdentity& a, const ModelIdentity& b) {
  if (!a.weights_hash.empty() && !b.weights_hash.empty()) return a.weights_hash == b.weights_hash;
  return canonical(a.folder.empty() ? a.spec : a.folder) == canonical(b.folder.empty() ? b.spec : b.folder);
}

std::optional<ModelIdentity> locate_recorded_model(const ModelIdentity& recorded) {
  for (const std::string& candidate : {recorded.folder, recorded.spec}) {
    if (candidate.empty()) continue;
    try {
      ModelIdentity found = identify_model(candidate);
      found.spec = recorded.spec;
      if (same_model(found, recorded)) return found;
    } catch (const Error&) {
      // not here (or unreadable): try the next candidate
    }
  }
  return std::nullopt;
}

ModelIdentity concept_base_model(const std::string& concept_dir) {
  const std::string path = (fs::path(concept_dir) / "concept.json").string();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) fail_file(path, "missing: not a concept folder");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file_text(path));
  } catch (const nlohmann::json::exception& e) {
    fail_file(path, std::string("not valid JSON: ") + e.what());
  }
  ModelIdentity m;
  auto text = [&](const char* key) {
    const auto it = j.find(key);
    return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
  };
  m.spec = text("base_model");
  m.folder = text("base_model_folder");
  m.weights_hash = text("base_model_weights_hash");
  return m;
}

std::string depth_model_for_concept(const std::string& concept_dir, const std::optional<std::string>& given,
                                    const std::string& fallback) {
  const ModelIdentity base = concept_base_model(concept_dir);
  const std::string manifest = (fs::path(concept_dir) / "concept.json").string();
  if (base.weights_hash.empty()) return given ? *given : fallback;  // an old concept: as before
  if (given) {
    const ModelIdentity other = identify_model(*given);
    if (!same_model(other, base))
      fail_file(manifest, "was learnt from " + describe(base) + ", but --depth-model " + describe(other) +
                              " holds other weights; paint the concept with "
                              "the model it was learnt from");
    return other.folder;
  }
  const auto found = locate_recorded_model(base);
  if (!found)
    fail_file(manifest, "was learnt from " + describe(base) +
                            ", which is not on this machine (or has changed); "
                            "give --depth-model with that model");
  return found->folder;
}

}  // namespace texture::models
