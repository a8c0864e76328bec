#include "nn/diffusion/concept.h"

#include <filesystem>
#include <set>
#include <system_error>

#include <unistd.h>

#include <ATen/ATen.h>

#include "core/disk_sync.h"
#include "core/error.h"
#include "core/file_util.h"
#include "nn/diffusion/clip_text.h"
#include "models/tokenizer.h"
#include "nn/diffusion/unet.h"
#include "nn/diffusion/weights.h"
#include "io/safetensors.h"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace texture::diffusion {
using models::ClipTokenizer;
namespace {

const char* kManifestName = "concept.json";
const char* kEmbedsName = "learned_embeds.safetensors";

std::string string_field(const json& j, const char* key, const std::string& path, bool required = true) {
  const auto it = j.find(key);
  if (it == j.end()) {
    if (required) fail_file(path, std::string("missing '") + key + "'");
    return "";
  }
  if (!it->is_string()) fail_file(path, std::string("'") + key + "' is not a string");
  return it->get<std::string>();
}

std::int64_t int_field(const json& j, const char* key, const std::string& path) {
  const auto it = j.find(key);
  if (it == j.end()) return 0;
  if (!it->is_number_integer() || it->get<std::int64_t>() < 0)
    fail_file(path, std::string("'") + key + "' is not a non-negative integer");
  return it->get<std::int64_t>();
}

}  // namespace

std::string view_token_for(const std::string& direction) { return "<" + direction + ">"; }

bool substitute_view_token(std::string& prompt, const std::string& view_token) {
  const std::string placeholder = kViewTokenPlaceholder;
  bool found = false;
  for (std::size_t at = prompt.find(placeholder); at != std::string::npos; at = prompt.find(placeholder, at)) {
    prompt.replace(at, placeholder.size(), view_token);
    at += view_token.size();
    found = true;
  }
  return found;
}

json ConceptManifest::to_json() const {
  json toks = json::array();
  for (const auto& t : tokens) {
    json e{{"token", t.token}, {"role", t.role}, {"init_word", t.init_word}};
    if (!t.direction.empty()) e["direction"] = t.direction;
    toks.push_back(e);
  }
  json j = {{"format", kConceptFormat},
            {"version", kConceptVersion},
            {"tokens", toks},
            {"hidden_size", hidden_size},
            {"base_model", base_model},
            {"training_steps", training_steps},
            {"seed", seed},
            {"dtype", dtype},
            {"loss", loss},
            {"embeddings", kEmbedsName},
            {"unet", "unet"}};
  if (!base_model_folder.empty()) j["base_model_folder"] = base_model_folder;
  if (!base_model_weights_hash.empty()) j["base_model_weights_hash"] = base_model_weights_hash;
  return j;
}

ConceptManifest ConceptManifest::from_json(const json& j, const std::string& path) {
  if (!j.is_object()) fail_file(path, "not a JSON object");
  if (string_field(j, "format", path) != kConceptFormat)
    fail_file(path, std::string("format is not '") + kConceptFormat + "'");
  const auto version = j.find("version");
  if (version == j.end() || !version->is_number_integer()) fail_file(path, "missing or invalid 'version'");
  if (version->get<int>() > kConceptVersion || version->get<int>() < 1)
    fail_file(path, "version " + std::to_string(version->get<int>()) + " is not supported (this build reads " +
                        std::to_string(kConceptVersion) + ")");
  ConceptManifest m;
  m.hidden_size = int_field(j, "hidden_size", path);
  if (m.hidden_size <= 0) fail_file(path, "missing or invalid 'hidden_size'");
  m.base_model = string_field(j, "base_model", path, false);
  m.base_model_folder = string_field(j, "base_model_folder", path, false);
  m.base_model_weights_hash = string_field(j, "base_model_weights_hash", path, false);
  m.training_steps = int_field(j, "training_steps", path);
  m.seed = static_cast<std::uint64_t>(int_field(j, "seed", path));
  m.dtype = string_field(j, "dtype", path, false);
  if (j.contains("loss")) m.loss = j["loss"];
  const auto toks = j.find("tokens");
  if (toks == j.end() || !toks->is_array() || toks->empty()) fail_file(path, "'tokens' must be a non-empty array");
  std::set<std::string> seen;
  for (const auto& e : *toks) {
    if (!e.is_object()) fail_file(path, "a token entry is not an object");
    ConceptToken t;
    t.token = string_field(e, "token", path);
    t.role = string_field(e, "role", path);
    t.direction = string_field(e, "direction", path, false);
    t.init_word = string_field(e, "init_word", path, false);
    if (t.token.empty()) fail_file(path, "an empty token string");
    if (t.role != "view" && t.role != "texture") fail_file(path, "token '" + t.token + "': role must be view or texture");
    if (t.role == "view" && t.direction.empty()) fail_file(path, "view token '" + t.token + "' has no direction");
    if (!seen.insert(t.token).second) fail_file(path, "token '" + t.token + "' listed twice");
    m.tokens.push_back(t);
  }
  return m;
}

const ConceptToken* ConceptManifest::view_token(const std::string& direction) const {
  for (const auto& t : tokens)
    if (t.role == "view" && t.direction == direction) return &t;
  return nullptr;
}

const ConceptToken* ConceptManifest::texture_token() const {
  for (const auto& t : tokens)
    if (t.role == "texture") return &t;
  return nullptr;
}

Concept load_concept(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) fail_file(dir, "not a folder (expected a concept folder from `texture learn`)");
  const std::string manifest_path = dir + "/" + kManifestName;
  if (!fs::exists(manifest_path, ec)) fail_file(manifest_path, "missing: not a concept folder");
  json j;
  try {
    j = json::parse(read_file_text(manifest_path));
  } catch (const json::exception& e) {
    fail_file(manifest_path, std::string("not valid JSON: ") + e.what());
  }
  Concept c;
  c.dir = dir;
  c.manifest = ConceptManifest::from_json(j, manifest_path);

  const std::string embeds_path = dir + "/" + kEmbedsName;
  if (!fs::exists(embeds_path, ec)) fail_file(embeds_path, "missing");
  const auto file = SafetensorsFile::open(embeds_path);
  for (const auto& t : c.manifest.tokens) {
    const TensorView* v = file->find(t.token);
    if (!v) fail_file(embeds_path, "no embedding for token '" + t.token + "'");
    if (v->dtype != DType::F32 && v->dtype != DType::F16 && v->dtype != DType::BF16)
      fail_file(embeds_path, "'" + t.token + "' is " + dtype_name(v->dtype) + ", expected a float tensor");
    if (v->shape.size() != 1 || v->shape[0] != c.manifest.hidden_size)
      fail_file(embeds_path, "'" + t.token + "' must have shape [" + std::to_string(c.manifest.hidden_size) +
                                 "] (hidden_size in concept.json)");
    at::Tensor e = tensor_from_view(*v, at::kFloat);
    if (!at::isfinite(e).all().item<bool>()) fail_file(embeds_path, "'" + t.token + "' has non-finite values");
    c.embeddings.push_back(e);
  }

  const std::string unet_dir = c.unet_dir();
  const json unet_config = read_component_config(unet_dir);
  require_class_name(unet_config, unet_dir + "/config.json", "UNet2DConditionModel");
  const UNetConfig uc = UNetConfig::from_json(unet_config, unet_dir + "/config.json");
  if (uc.in_channels != 5)
    fail_file(unet_dir + "/config.json", "in_channels is " + std::to_string(uc.in_channels) +
                                             ", but a concept holds a depth UNet (5 input channels)");
  if (uc.cross_attention_dim != c.manifest.hidden_size)
    fail_file(unet_dir + "/config.json", "cross_attention_dim " + std::to_string(uc.cross_attention_dim) +
                                             " differs from the concept's hidden_size " +
                                             std::to_string(c.manifest.hidden_size));
  find_weights_file(unet_dir, "diffusion_pytorch_model");
  return c;
}

void apply_concept_tokens(const Concept& learned, ClipTokenizer& tokenizer, CLIPTextModelImpl& text_encoder) {
  const std::string embeds_path = learned.dir + "/" + kEmbedsName;
  const auto hidden = text_encoder.token_embedding().size(1);
  if (hidden != learned.manifest.hidden_size)
    fail_file(embeds_path, "embeddings have " + std::to_string(learned.manifest.hidden_size) +
                               " values, the text encoder's hidden size is " + std::to_string(hidden) +
                               " (a concept learnt on another model)");
  std::vector<at::Tensor> rows;
  for (std::size_t i = 0; i < learned.manifest.tokens.size(); ++i) {
    const auto& tok = learned.manifest.tokens[i].token;
    const auto expected = text_encoder.token_embedding().size(0) + static_cast<std::int64_t>(rows.size());
    if (static_cast<std::int64_t>(tokenizer.vocab_size()) != expected)
      fail_file(embeds_path, "token '" + tok + "': the tokenizer has " + std::to_string(tokenizer.vocab_size()) +
                                 " tokens but the text encoder " + std::to_string(expected) + " rows");
    const auto id = tokenizer.add_token(tok);
    if (id != expected) fail_file(embeds_path, "token '" + tok + "' is already known to the tokenizer");
    rows.push_back(learned.embeddings[i]);
  }
  text_encoder.add_token_rows(at::stack(rows));
}

void save_concept(const std::string& dir, const ConceptManifest& manifest, const std::vector<at::Tensor>& embeddings,
                  const UNet2DConditionModelImpl& unet,
                  const std::function<void(const std::string& staging_dir)>& extra) {
  if (embeddings.size() != manifest.tokens.size()) fail("concept: one embedding per token is required");
  fs::path target = fs::absolute(dir).lexically_normal();
  if (target.filename().empty()) target = target.parent_path();  // "concept/" -> "concept"
  std::error_code ec;
  if (fs::exists(target, ec)) {
    if (!fs::is_directory(target, ec)) fail_file(dir, "exists and is not a folder");
    if (!fs::exists(target / kManifestName, ec) && !fs::is_empty(target, ec))
      fail_file(dir, "exists, is not empty and is not a concept folder; refusing to replace it");
  }
  const std::string suffix = std::to_string(::getpid());
  const fs::path staging = target.string() + ".tmp-" + suffix;
  fs::remove_all(staging, ec);
  try {
    fs::create_directories(staging / "unet");
    SafetensorsWriter w;
    for (std::size_t i = 0; i < embeddings.size(); ++i)
      add_tensor(w, manifest.tokens[i].token, embeddings[i].reshape({-1}));
    w.set_metadata("format", "pt");
    w.write((staging / kEmbedsName).string());
    write_text_atomically(staging / "unet" / "config.json", unet.config().to_json().dump(2) + "\n");
    save_weights(unet, (staging / "unet" / "diffusion_pytorch_model.safetensors").string(), DType::F32);
    if (extra) extra(staging.string());
    write_text_atomically(staging / kManifestName, manifest.to_json().dump(2) + "\n");
    // Everything staged is on disk before the swap, and the swap itself after it (power cuts).
    sync_tree_to_disk(staging);
  } catch (...) {
    // A failed save (a full disk) leaves the previous concept as it was and no half-written
    // staging folder beside it (a 5 GB one filled the disk further).
    fs::remove_all(staging, ec);
    throw;
  }
  // Swap: the old folder moves aside, the new one takes its name, the old one goes.
  const fs::path old = target.string() + ".old-" + suffix;
  fs::remove_all(old, ec);
  if (fs::exists(target, ec)) {
    fs::rename(target, old, ec);
    if (ec) fail_file(dir, "cannot replace the folder: " + ec.message());
  }
  fs::rename(staging, target, ec);
  if (ec) fail_file(dir, "cannot move the new concept into place: " + ec.message());
  sync_to_disk(target.parent_path().empty() ? fs::path(".") : target.parent_path());
  fs::remove_all(old, ec);
}

}  // namespace texture::diffusion
