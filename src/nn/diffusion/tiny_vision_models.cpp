#include "nn/diffusion/tiny_vision_models.h"

#include <filesystem>

#include "core/error.h"
#include "core/file_util.h"
#include "nn/diffusion/vision_layers.h"
#include "nn/diffusion/weights.h"

namespace texture::diffusion {
namespace fs = std::filesystem;
using json = nlohmann::json;

bool is_vision_model_kind(const std::string& n) {
  return n == "dpt-hybrid" || n == "dpt" || n == "u2netp" || n == "u2net";
}

VisionModelKind parse_vision_model_kind(const std::string& n) {
  if (n == "dpt-hybrid") return VisionModelKind::DPTHybrid;
  if (n == "dpt") return VisionModelKind::DPT;
  if (n == "u2netp") return VisionModelKind::U2NetP;
  if (n == "u2net") return VisionModelKind::U2Net;
  fail("unknown model kind \"" + n + "\" (dpt-hybrid, dpt, u2netp or u2net)");
}

json random_dpt_config(bool hybrid, bool full) {
  json j;
  j["architectures"] = {"DPTForDepthEstimation"};
  j["model_type"] = "dpt";
  j["transformers_version"] = "4.27.1";
  j["hidden_act"] = "gelu";
  j["layer_norm_eps"] = 1e-12;
  j["qkv_bias"] = true;
  j["num_channels"] = 3;
  j["patch_size"] = 16;
  j["readout_type"] = "project";
  j["head_in_index"] = -1;
  j["use_batch_norm_in_fusion_residual"] = false;
  j["image_size"] = full ? 384 : 64;
  j["fusion_hidden_size"] = full ? 256 : 16;
  j["is_hybrid"] = hybrid;
  if (hybrid) {
    j["hidden_size"] = full ? 768 : 32;
    j["num_hidden_layers"] = full ? 12 : 4;
    j["num_attention_heads"] = full ? 12 : 4;
    j["intermediate_size"] = full ? 3072 : 69;
    j["backbone_out_indices"] = full ? json{2, 5, 8, 11} : json{0, 1, 2, 3};
    j["neck_hidden_sizes"] = full ? json{256, 512, 768, 768} : json{16, 24, 32, 32};
    j["reassemble_factors"] = {1, 1, 1, 0.5};
    j["neck_ignore_stages"] = {0, 1};
    json b;
    b["model_type"] = "bit";
    b["layer_type"] = "bottleneck";
    b["global_padding"] = "same";
    b["embedding_dynamic_padding"] = true;
    b["hidden_act"] = "relu";
    b["num_channels"] = 3;
    b["output_stride"] = 32;
    b["width_factor"] = 1;
    b["out_features"] = {"stage1", "stage2", "stage3"};
    b["embedding_size"] = full ? 64 : 8;
    b["num_groups"] = full ? 32 : 4;
    b["depths"] = full ? json{3, 4, 9} : json{1, 1, 2};
    b["hidden_sizes"] = full ? json{256, 512, 1024} : json{16, 24, 48};
    j["backbone_config"] = b;
    const std::int64_t grid = j["image_size"].get<std::int64_t>() / 16;
    j["backbone_featmap_shape"] = {1, full ? 1024 : 48, grid, grid};
  } else {
    j["hidden_size"] = full ? 1024 : 32;
    j["num_hidden_layers"] = full ? 24 : 4;
    j["num_attention_heads"] = full ? 16 : 4;
    j["intermediate_size"] = full ? 4096 : 67;
    j["backbone_out_indices"] = full ? json{5, 11, 17, 23} : json{0, 1, 2, 3};
    j["neck_hidden_sizes"] = full ? json{256, 512, 1024, 1024} : json{8, 16, 24, 32};
    j["reassemble_factors"] = {4, 2, 1, 0.5};
    j["neck_ignore_stages"] = json::array();
    j["backbone_config"] = nullptr;
  }
  return j;
}

json dpt_preprocessor_config(std::int64_t size) {
  return {{"feature_extractor_type", "DPTFeatureExtractor"},
          {"do_resize", true},
          {"size", size},
          {"keep_aspect_ratio", false},
          {"ensure_multiple_of", 1},
          {"resample", 3},
          {"do_normalize", true},
          {"image_mean", {0.5, 0.5, 0.5}},
          {"image_std", {0.5, 0.5, 0.5}}};
}

DPTForDepthEstimation random_dpt(const DPTConfig& c, c10::ScalarType dtype, std::uint64_t seed) {
  DPTForDepthEstimation m(c, LayerAlloc{dtype});
  init_random_vision_weights(*m, seed);
  m->eval();
  return m;
}

U2Net random_u2net(const U2NetConfig& c, c10::ScalarType dtype, std::uint64_t seed) {
  U2Net m(c, LayerAlloc{dtype});
  init_random_vision_weights(*m, seed);
  m->eval();
  return m;
}

void make_random_vision_model(const std::string& out_dir, VisionModelKind kind, bool full, std::uint64_t seed) {
  fs::create_directories(out_dir);
  const DType stored = full ? DType::F16 : DType::F32;
  if (kind == VisionModelKind::DPTHybrid || kind == VisionModelKind::DPT) {
    const json j = random_dpt_config(kind == VisionModelKind::DPTHybrid, full);
    const auto config = DPTConfig::from_json(j, out_dir + "/config.json");
    auto m = random_dpt(config, c10::kFloat, seed);
    save_weights(*m, out_dir + "/model.safetensors", stored);
    write_text_atomically(out_dir + "/config.json", j.dump(2) + "\n");
    write_text_atomically(out_dir + "/preprocessor_config.json", dpt_preprocessor_config(config.image_size).dump(2) + "\n");
    return;
  }
  const auto config = kind == VisionModelKind::U2Net ? U2NetConfig::u2net() : U2NetConfig::u2netp();
  auto m = random_u2net(config, c10::kFloat, seed);
  save_weights(*m, out_dir + "/model.safetensors", stored);
}

}  // namespace texture::diffusion
