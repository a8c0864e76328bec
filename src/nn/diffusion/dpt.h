// transformers 4.27 DPTForDepthEstimation: a ViT (plain patch embedding, Intel/dpt-large, or a
// BiT ResNet stem with weight-standardised convolutions, the DPT-hybrid of
// stabilityai/stable-diffusion-2-depth's depth_estimator/), reassemble stage, feature fusion
// and the depth head. Submodule names mirror the library's state_dict ("dpt.embeddings.*",
// "dpt.encoder.layer.N.*", "neck.*", "head.head.N.*"); every size comes from config.json.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include "nn/diffusion/layers.h"

namespace texture::diffusion {

// BitConfig (backbone_config of a hybrid DPT): only the bottleneck (non-preactivation) layout
// that ViT-hybrid checkpoints use.
struct BitBackboneConfig {
  std::int64_t num_channels = 3;
  std::int64_t embedding_size = 64;
  std::vector<std::int64_t> depths;        // layers per stage (one stage per out_feature)
  std::vector<std::int64_t> hidden_sizes;  // output channels per stage
  std::int64_t num_groups = 32;
  std::int64_t output_stride = 32;
  double width_factor = 1;
  bool same_padding = true;      // global_padding "SAME" (TF-style, dynamic for strided convs)
  bool dynamic_pool_pad = true;  // embedding_dynamic_padding
};

struct DPTConfig {
  std::int64_t hidden_size = 768;
  std::int64_t num_hidden_layers = 12;
  std::int64_t num_attention_heads = 12;
  std::int64_t intermediate_size = 3072;
  double layer_norm_eps = 1e-12;
  std::int64_t image_size = 384;
  std::int64_t patch_size = 16;
  std::int64_t num_channels = 3;
  bool qkv_bias = true;
  bool is_hybrid = false;
  std::vector<std::int64_t> backbone_out_indices;
  std::vector<std::int64_t> neck_hidden_sizes;
  std::vector<double> reassemble_factors;
  std::vector<std::int64_t> neck_ignore_stages;
  std::string readout_type = "project";  // project | add | ignore
  std::int64_t fusion_hidden_size = 256;
  std::int64_t head_in_index = -1;
  bool use_batch_norm_in_fusion_residual = false;
  BitBackboneConfig backbone;  // is_hybrid only
  nlohmann::json raw;          // the file as read (written back by make-tiny-model)

  static DPTConfig from_json(const nlohmann::json& j, const std::string& path);
};

class DPTForDepthEstimationImpl : public torch::nn::Module {
 public:
  explicit DPTForDepthEstimationImpl(const DPTConfig& config, LayerAlloc alloc = {});

  // pixel_values [B, C, H, W] (normalised; H, W multiples of patch_size; the hybrid only at
  // image_size, as transformers 4.27) -> predicted_depth [B, H, W].
  torch::Tensor forward(const torch::Tensor& pixel_values);

  // Replaces every weight-standardised convolution's weight by its standardised form, once
  // after loading (the reference standardises on every call; the weights never change here).
  void standardize_weights();

  // Captures "embeddings" and "neck_last" (the fixture's intermediate.* names).
  void capture_intermediates(std::map<std::string, torch::Tensor>* sink) { capture_ = sink; }
  const DPTConfig& config() const { return config_; }

  struct Parts;  // the typed handles of the submodules (dpt.cpp)

 private:
  DPTConfig config_;
  std::shared_ptr<Parts> parts_;
  std::map<std::string, torch::Tensor>* capture_ = nullptr;
};
TORCH_MODULE(DPTForDepthEstimation);

// DIR/config.json (model_type "dpt", architectures DPTForDepthEstimation if given) and
// DIR/model.safetensors; loaded in float32, standardised, then converted to dtype / device.
DPTForDepthEstimation load_dpt(const std::string& dir, c10::ScalarType dtype, const c10::Device& device);

}  // namespace texture::diffusion
