#include "models/model_folder.h"

#include <cctype>
#include <cstdlib>
#include <filesystem>

#include "core/error.h"
#include "core/file_util.h"

namespace texture::models {
namespace {

namespace fs = std::filesystem;

std::string env(const char* name) {
  const char* v = std::getenv(name);
  return v && *v ? std::string(v) : std::string();
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.pop_back();
  std::size_t b = 0;
  while (b < s.size() && (s[b] == ' ' || s[b] == '\t')) ++b;
  return s.substr(b);
}

bool is_repo_id(const std::string& s) {
  const auto slash = s.find('/');
  if (slash == std::string::npos || slash == 0 || s.find('/', slash + 1) != std::string::npos) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.' || c == '/' || c == '@'))
      return false;
  return s.find("..") == std::string::npos;
}

bool has_safetensors(const fs::path& dir, const std::string& stem) {
  return fs::exists(dir / (stem + ".safetensors")) || fs::exists(dir / (stem + ".fp16.safetensors"));
}

// Checks one component folder; returns it.
std::string check_component(const fs::path& root, const std::string& name, const std::string& index_path) {
  const fs::path dir = root / name;
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    fail_file(dir.string(), "missing: " + index_path + " lists '" + name + "' but the folder is not there");
  auto need = [&](const fs::path& f) {
    if (!fs::is_regular_file(f, ec)) fail_file(f.string(), "missing (incomplete model download?)");
  };
  if (name == "scheduler") {
    need(dir / "scheduler_config.json");
  } else if (name == "tokenizer") {
    need(dir / "vocab.json");
    need(dir / "merges.txt");
  } else {
    need(dir / "config.json");
    const std::string stem = name == "text_encoder" ? "model" : "diffusion_pytorch_model";
    if (!has_safetensors(dir, stem)) {
      const bool pickle = fs::exists(dir / (stem + ".bin")) || fs::exists(dir / (stem + ".fp16.bin"));
      fail_file(dir.string(), "no " + stem + ".safetensors (or .fp16.safetensors)" +
                                  std::string(pickle ? "; only a PyTorch pickle (.bin) is there, which is not read "
                                                       "(convert it to safetensors)"
                                                     : ""));
    }
  }
  return dir.string();
}

}  // namespace

std::string hf_hub_cache_dir() {
  if (auto v = env("HF_HUB_CACHE"); !v.empty()) return v;
  if (auto v = env("HUGGINGFACE_HUB_CACHE"); !v.empty()) return v;
  if (auto v = env("HF_HOME"); !v.empty()) return (fs::path(v) / "hub").string();
  if (auto v = env("XDG_CACHE_HOME"); !v.empty()) return (fs::path(v) / "huggingface" / "hub").string();
  const std::string home = env("HOME");
  return (fs::path(home.empty() ? "." : home) / ".cache" / "huggingface" / "hub").string();
}

std::string resolve_model_location(const std::string& spec) {
  std::error_code ec;
  if (spec.empty()) fail("model: empty path");
  if (fs::is_directory(spec, ec)) return spec;
  if (fs::exists(spec, ec)) fail_file(spec, "is a file, expected a diffusers model folder");
  if (!is_repo_id(spec))
    fail_file(spec, "no such folder (and not a Hugging Face repo id ORG/NAME)");
  std::string repo = spec, revision = "main";
  if (const auto at = spec.find('@'); at != std::string::npos) {
    repo = spec.substr(0, at);
    revision = spec.substr(at + 1);
    if (revision.empty() || revision.find('/') != std::string::npos) fail("model '" + spec + "': bad revision");
  }
  const auto slash = repo.find('/');
  const fs::path cache = hf_hub_cache_dir();
  const fs::path repo_dir = cache / ("models--" + repo.substr(0, slash) + "--" + repo.substr(slash + 1));
  if (!fs::is_directory(repo_dir, ec))
    fail("model '" + spec + "': not a folder, and not in the Hugging Face cache (looked for " + repo_dir.string() +
         "; download it once with `huggingface-cli download " + repo + "` or set HF_HOME)");
  std::string snapshot = revision;
  const fs::path ref = repo_dir / "refs" / revision;
  if (fs::is_regular_file(ref, ec)) snapshot = trim(read_file_text(ref));
  const fs::path dir = repo_dir / "snapshots" / snapshot;
  if (snapshot.empty() || snapshot.find('/') != std::string::npos || !fs::is_directory(dir, ec))
    fail("model '" + spec + "': revision '" + revision + "' has no snapshot in " + (repo_dir / "snapshots").string());
  return dir.string();
}

ModelFolder ModelFolder::open(const std::string& spec, const std::string& expected_pipeline, int unet_in_channels) {
  ModelFolder m;
  m.root = resolve_model_location(spec);
  const fs::path root(m.root);
  const fs::path index_path = root / "model_index.json";
  std::error_code ec;
  if (!fs::is_regular_file(index_path, ec)) {
    std::string hint;
    if (fs::exists(root / "config.json") || fs::exists(root / "scheduler_config.json"))
      hint = " (this looks like one component folder; give the model folder above it)";
    fail_file(m.root, "not a diffusers model folder: no model_index.json" + hint);
  }
  try {
    m.index = nlohmann::json::parse(read_file_text(index_path));
  } catch (const nlohmann::json::exception& e) {
    fail_file(index_path.string(), std::string("not valid JSON: ") + e.what());
  }
  if (!m.index.is_object() || !m.index.contains("_class_name") || !m.index["_class_name"].is_string())
    fail_file(index_path.string(), "not a diffusers model index (no _class_name)");
  m.pipeline = m.index["_class_name"].get<std::string>();
  if (!expected_pipeline.empty() && m.pipeline != expected_pipeline)
    fail_file(index_path.string(), "is a " + m.pipeline + ", expected " + expected_pipeline);
  // Components are "name": [library, class] entries; those this project runs are checked.
  auto listed = [&](const char* name) {
    const auto it = m.index.find(name);
    return it != m.index.end() && it->is_array() && it->size() == 2 && !(*it)[0].is_null();
  };
  for (const char* name : {"unet", "vae", "text_encoder", "tokenizer", "scheduler"}) {
    if (!listed(name)) fail_file(index_path.string(), std::string("has no '") + name + "' component");
  }
  m.unet = check_component(root, "unet", index_path.string());
  m.vae = check_component(root, "vae", index_path.string());
  m.text_encoder = check_component(root, "text_encoder", index_path.string());
  m.tokenizer = check_component(root, "tokenizer", index_path.string());
  m.scheduler = check_component(root, "scheduler", index_path.string());
  if (unet_in_channels > 0) {
    const fs::path cfg = fs::path(m.unet) / "config.json";
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(read_file_text(cfg));
    } catch (const nlohmann::json::exception& e) {
      fail_file(cfg.string(), std::string("not valid JSON: ") + e.what());
    }
    const auto it = j.find("in_channels");
    const long long got = it != j.end() && it->is_number_integer() ? it->get<long long>() : -1;
    if (got != unet_in_channels) {
      const std::string kind = unet_in_channels == 5   ? "a depth UNet (5 input channels)"
                               : unet_in_channels == 9 ? "an inpainting UNet (9 input channels)"
                                                       : std::to_string(unet_in_channels) + " input channels";
      fail_file(cfg.string(), "in_channels is " + (got < 0 ? std::string("missing") : std::to_string(got)) + ", " +
                                  kind + " is required");
    }
  }
  return m;
}

}  // namespace texture::models
