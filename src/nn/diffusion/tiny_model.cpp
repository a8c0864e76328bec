#include "nn/diffusion/tiny_model.h"

#include <filesystem>

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <torch/utils.h>

#include "core/error.h"
#include "core/file_util.h"
#include "nn/diffusion/tiny_vision_models.h"
#include "nn/diffusion/weights.h"

namespace texture::diffusion {
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

void finish_random_init(torch::nn::Module& m, std::uint64_t seed) {
  torch::NoGradGuard no_grad;
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed ^ 0x9e3779b97f4a7c15ull);
  for (auto& p : m.named_parameters(true)) {
    const std::string& name = p.key();
    torch::Tensor t = p.value();
    auto noise = [&](double mean, double stddev) {
      auto tmp = at::empty(t.sizes(), at::kFloat);
      tmp.normal_(mean, stddev, gen);
      t.copy_(tmp);
    };
    if (ends_with(name, "embedding.weight")) {
      noise(0.0, 0.02);
    } else if (ends_with(name, ".bias")) {
      noise(0.0, 0.05);
    } else if (t.dim() == 1 && ends_with(name, ".weight")) {  // GroupNorm / LayerNorm scales
      noise(1.0, 0.1);
    }
  }
  for (auto& p : m.parameters(true))
    if (!at::isfinite(p).all().item<bool>()) fail("random model: a parameter was left uninitialised");
}

namespace {

// GPT-2 / CLIP bytes_to_unicode: printable Latin-1 bytes map to themselves, the others to
// U+0100 upwards, in this order.
std::vector<std::pair<int, int>> byte_symbols() {
  std::vector<std::pair<int, int>> r;  // (byte, code point), in vocabulary order
  std::vector<bool> direct(256, false);
  for (int b = '!'; b <= '~'; ++b) direct[b] = true;
  for (int b = 0xA1; b <= 0xAC; ++b) direct[b] = true;
  for (int b = 0xAE; b <= 0xFF; ++b) direct[b] = true;
  for (int b = 0; b < 256; ++b)
    if (direct[b]) r.push_back({b, b});
  int n = 0;
  for (int b = 0; b < 256; ++b)
    if (!direct[b]) r.push_back({b, 256 + n++});
  return r;
}

std::string utf8(int cp) {
  std::string s;
  if (cp < 0x80) {
    s += char(cp);
  } else if (cp < 0x800) {
    s += char(0xC0 | (cp >> 6));
    s += char(0x80 | (cp & 0x3F));
  } else {
    s += char(0xE0 | (cp >> 12));
    s += char(0x80 | ((cp >> 6) & 0x3F));
    s += char(0x80 | (cp & 0x3F));
  }
  return s;
}

void write_json(const fs::path& path, const json& j) { write_text_atomically(path, j.dump(2) + "\n"); }

}  // namespace

ModelKind parse_model_kind(const std::string& name) {
  if (name == "depth") return ModelKind::Depth;
  if (name == "inpaint") return ModelKind::Inpaint;
  fail("--kind " + name + ": expected depth or inpaint");
}

UNetConfig random_unet_config(ModelKind kind, bool full_size) {
  UNetConfig c;
  c.in_channels = kind == ModelKind::Depth ? 5 : 9;
  c.out_channels = 4;
  c.down_block_types = {"CrossAttnDownBlock2D", "CrossAttnDownBlock2D", "CrossAttnDownBlock2D", "DownBlock2D"};
  c.up_block_types = {"UpBlock2D", "CrossAttnUpBlock2D", "CrossAttnUpBlock2D", "CrossAttnUpBlock2D"};
  c.layers_per_block = 2;
  c.transformer_layers_per_block = {1, 1, 1, 1};
  c.use_linear_projection = true;
  c.norm_num_groups = 32;
  if (full_size) {  // stabilityai/stable-diffusion-2-depth and -inpainting unet/config.json
    c.block_out_channels = {320, 640, 1280, 1280};
    c.attention_heads = {5, 10, 20, 20};
    c.cross_attention_dim = 1024;
    c.sample_size = 64;
  } else {  // the reference fixtures' sizes
    c.block_out_channels = {32, 32, 64, 64};
    c.attention_heads = {2, 2, 4, 4};
    c.cross_attention_dim = 32;
    c.sample_size = 64;
  }
  return c;
}

VAEConfig random_vae_config(bool full_size) {
  VAEConfig c;
  c.block_out_channels = full_size ? std::vector<std::int64_t>{128, 256, 512, 512}
                                   : std::vector<std::int64_t>{32, 32, 64, 64};
  c.layers_per_block = full_size ? 2 : 1;
  c.norm_num_groups = 32;
  c.latent_channels = 4;
  c.scaling_factor = 0.18215;
  c.sample_size = full_size ? 768 : 512;
  return c;
}

CLIPTextConfig random_text_config(bool full_size, std::int64_t tokenizer_vocab_size) {
  CLIPTextConfig c;
  c.hidden_act = "gelu";
  c.max_position_embeddings = 77;
  c.layer_norm_eps = 1e-5;
  c.eos_token_id = 2;  // as in the SD2 text_encoder config (legacy pooler rule)
  if (full_size) {  // stabilityai/stable-diffusion-2-depth text_encoder/config.json
    c.vocab_size = 49408;
    c.hidden_size = 1024;
    c.intermediate_size = 4096;
    c.num_hidden_layers = 23;
    c.num_attention_heads = 16;
  } else {
    c.vocab_size = tokenizer_vocab_size;
    c.hidden_size = 32;
    c.intermediate_size = 64;
    c.num_hidden_layers = 2;
    c.num_attention_heads = 4;
  }
  return c;
}

UNet2DConditionModel random_unet(const UNetConfig& c, c10::ScalarType dtype, std::uint64_t seed) {
  UNet2DConditionModel m(c, LayerAlloc{dtype});
  init_random_weights(*m, seed);
  finish_random_init(*m, seed);
  m->eval();
  return m;
}

AutoencoderKL random_vae(const VAEConfig& c, c10::ScalarType dtype, std::uint64_t seed) {
  AutoencoderKL m(c, LayerAlloc{dtype});
  init_random_weights(*m, seed);
  finish_random_init(*m, seed);
  m->eval();
  return m;
}

CLIPTextModel random_text_encoder(const CLIPTextConfig& c, c10::ScalarType dtype, std::uint64_t seed) {
  CLIPTextModel m(c, LayerAlloc{dtype});
  init_random_weights(*m, seed);
  finish_random_init(*m, seed);
  m->eval();
  return m;
}

TinyVocabulary tiny_vocabulary(std::size_t pad_to) {
  TinyVocabulary v;
  const auto symbols = byte_symbols();
  for (const auto& s : symbols) v.tokens.push_back(utf8(s.second));
  for (const auto& s : symbols) v.tokens.push_back(utf8(s.second) + "</w>");
  // A few merges, each joining symbols that exist when it is applied (rank order), enough to
  // exercise multi-symbol BPE on prompts like "a photo of the cat".
  // ("c a" ranks before "a t</w>" so that "cat" becomes one token.)
  v.merges = {{"t", "h"},    {"th", "e</w>"}, {"i", "n"},   {"in", "g</w>"}, {"a", "n"},      {"an", "d</w>"},
              {"o", "f</w>"}, {"e", "r</w>"},  {"o", "n</w>"}, {"c", "a"},     {"ca", "t</w>"}, {"a", "t</w>"},
              {"p", "h"},    {"ph", "o"},     {"pho", "t"}, {"phot", "o</w>"}};
  for (const auto& m : v.merges) v.tokens.push_back(m.first + m.second);
  for (std::size_t i = 0; v.tokens.size() + 2 < pad_to; ++i) v.tokens.push_back("<|unused" + std::to_string(i) + "|>");
  v.tokens.push_back("<|startoftext|>");
  v.tokens.push_back("<|endoftext|>");
  return v;
}

void write_tokenizer_folder(const std::string& dir, const TinyVocabulary& v) {
  fs::create_directories(dir);
  json vocab = json::object();
  for (std::size_t i = 0; i < v.tokens.size(); ++i) vocab[v.tokens[i]] = i;
  write_text_atomically(fs::path(dir) / "vocab.json", vocab.dump() + "\n");
  std::string merges = "#version: 0.2\n";
  for (const auto& m : v.merges) merges += m.first + " " + m.second + "\n";
  write_text_atomically(fs::path(dir) / "merges.txt", merges);
  // As in the SD2 repositories: pad token "!" (id 0).
  json special = {{"bos_token", "<|startoftext|>"}, {"eos_token", "<|endoftext|>"}, {"pad_token", "!"},
                  {"unk_token", "<|endoftext|>"}};
  write_json(fs::path(dir) / "special_tokens_map.json", special);
  json config = special;
  config["tokenizer_class"] = "CLIPTokenizer";
  config["model_max_length"] = 77;
  config["do_lower_case"] = true;
  config["errors"] = "replace";
  write_json(fs::path(dir) / "tokenizer_config.json", config);
}

void make_random_model(const std::string& out_dir, const MakeModelOptions& o) {
  const fs::path root(out_dir);
  std::error_code ec;
  if (fs::exists(root, ec) && !fs::is_directory(root, ec)) fail_file(out_dir, "exists and is not a folder");
  fs::create_directories(root, ec);
  if (ec) fail_file(out_dir, "cannot create the folder: " + ec.message());
  const DType on_disk = o.full_size ? DType::F16 : DType::F32;
  // Generated in float32 (so that tiny and full-size draws do not depend on a dtype), saved
  // in `on_disk`; one component at a time to bound memory.
  // Full size: the tokenizer has the text encoder's 49408 rows (training checks they agree).
  const auto vocab = tiny_vocabulary(o.full_size ? random_text_config(true, 0).vocab_size : 0);
  write_tokenizer_folder((root / "tokenizer").string(), vocab);
  {
    const auto c = random_text_config(o.full_size, static_cast<std::int64_t>(vocab.tokens.size()));
    auto m = random_text_encoder(c, c10::kFloat, o.seed + 3);
    fs::create_directories(root / "text_encoder");
    json j = c.to_json();
    write_json(root / "text_encoder" / "config.json", j);
    save_weights(*m, (root / "text_encoder" / "model.safetensors").string(), on_disk);
  }
  {
    const auto c = random_vae_config(o.full_size);
    auto m = random_vae(c, c10::kFloat, o.seed + 2);
    fs::create_directories(root / "vae");
    write_json(root / "vae" / "config.json", c.to_json());
    save_weights(*m, (root / "vae" / "diffusion_pytorch_model.safetensors").string(), on_disk);
  }
  {
    const auto c = random_unet_config(o.kind, o.full_size);
    auto m = random_unet(c, c10::kFloat, o.seed + (o.kind == ModelKind::Depth ? 0 : 1));
    fs::create_directories(root / "unet");
    write_json(root / "unet" / "config.json", c.to_json());
    save_weights(*m, (root / "unet" / "diffusion_pytorch_model.safetensors").string(), on_disk);
  }
  if (o.kind == ModelKind::Depth) {
    // stabilityai/stable-diffusion-2-depth ships its depth estimator (a DPT-hybrid) and the
    // feature extractor's preprocessor_config.json too: photos (learn --images) need them.
    const fs::path estimator = root / "depth_estimator";
    make_random_vision_model(estimator.string(), VisionModelKind::DPTHybrid, o.full_size, o.seed + 4);
    fs::create_directories(root / "feature_extractor");
    fs::rename(estimator / "preprocessor_config.json", root / "feature_extractor" / "preprocessor_config.json");
  }
  fs::create_directories(root / "scheduler");
  // stabilityai/stable-diffusion-2-depth scheduler/scheduler_config.json (PNDM, skip_prk_steps).
  json sched = {{"_class_name", "PNDMScheduler"}, {"_diffusers_version", "0.8.0"},  {"beta_end", 0.012},
                {"beta_schedule", "scaled_linear"}, {"beta_start", 0.00085},       {"clip_sample", false},
                {"num_train_timesteps", 1000},      {"prediction_type", "epsilon"}, {"set_alpha_to_one", false},
                {"skip_prk_steps", true},           {"steps_offset", 1},           {"trained_betas", nullptr}};
  write_json(root / "scheduler" / "scheduler_config.json", sched);
  json index;
  if (o.kind == ModelKind::Depth) {
    index["_class_name"] = "StableDiffusionDepth2ImgPipeline";
    index["depth_estimator"] = {"transformers", "DPTForDepthEstimation"};
    index["feature_extractor"] = {"transformers", "DPTFeatureExtractor"};
  } else {
    index["_class_name"] = "StableDiffusionInpaintPipeline";
    index["feature_extractor"] = {nullptr, nullptr};
    index["safety_checker"] = {nullptr, nullptr};
    index["requires_safety_checker"] = false;
  }
  index["_diffusers_version"] = "0.25.0";
  index["scheduler"] = {"diffusers", "PNDMScheduler"};
  index["text_encoder"] = {"transformers", "CLIPTextModel"};
  index["tokenizer"] = {"transformers", "CLIPTokenizer"};
  index["unet"] = {"diffusers", "UNet2DConditionModel"};
  index["vae"] = {"diffusers", "AutoencoderKL"};
  write_json(root / "model_index.json", index);
}

}  // namespace texture::diffusion
