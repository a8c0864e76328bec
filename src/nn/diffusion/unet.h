// UNet2DConditionModel of the Stable Diffusion 1.x/2.x family (diffusers 0.25), as a
// torch::nn::Module whose submodule names mirror diffusers' state_dict keys
// (down_blocks.0.attentions.0.transformer_blocks.0.attn1.to_q.weight, ...), so the same
// module loads a diffusers checkpoint and can be trained by the transfer layer.
// Every size comes from config.json; tests/fixtures/reference/README.md lists the quirks matched
// here (head-count quirk, [cos, sin] embedding, skip order, explicit upsample sizes, ...).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include "nn/diffusion/layers.h"

namespace texture::diffusion {

struct UNetConfig {
  std::int64_t in_channels = 4;
  std::int64_t out_channels = 4;
  std::vector<std::int64_t> block_out_channels;
  std::vector<std::string> down_block_types;  // CrossAttnDownBlock2D | DownBlock2D
  std::vector<std::string> up_block_types;    // UpBlock2D | CrossAttnUpBlock2D
  std::string mid_block_type = "UNetMidBlock2DCrossAttn";
  std::int64_t layers_per_block = 2;
  // Heads per block: num_attention_heads, or (the diffusers quirk) attention_head_dim.
  std::vector<std::int64_t> attention_heads;
  std::vector<std::int64_t> transformer_layers_per_block;  // per down block
  std::int64_t cross_attention_dim = 0;
  std::int64_t norm_num_groups = 32;
  double norm_eps = 1e-5;
  bool use_linear_projection = false;
  bool flip_sin_to_cos = true;
  double freq_shift = 0;
  std::int64_t downsample_padding = 1;
  double mid_block_scale_factor = 1;
  bool upcast_attention = false;
  std::int64_t sample_size = 64;

  // Reads a diffusers config.json; unsupported options (class/addition embeddings, other
  // activations, time_scale_shift "scale_shift", ...) are an Error naming `path`.
  static UNetConfig from_json(const nlohmann::json& j, const std::string& path);
  nlohmann::json to_json() const;  // a complete diffusers-0.25 config.json
};

struct CacheBranch;
struct DeepCacheFeatures;

namespace unet_detail {
class TimestepEmbeddingImpl;
class DownBlockImpl;
class MidBlockImpl;
class UpBlockImpl;
}  // namespace unet_detail

class UNet2DConditionModelImpl : public torch::nn::Module {
 public:
  explicit UNet2DConditionModelImpl(const UNetConfig& config, LayerAlloc alloc = {});

  // sample [B, in_channels, h, w]; timesteps: a scalar / [1] (broadcast over B) or [B],
  // integer or float; encoder_hidden_states [B, seq, cross_attention_dim]. Returns the
  // predicted noise [B, out_channels, h, w] in the sample's dtype.
  torch::Tensor forward(const torch::Tensor& sample, const torch::Tensor& timesteps,
                        const torch::Tensor& encoder_hidden_states);

  // While set, forward() stores the outputs of time_proj, time_embedding, conv_in,
  // down_blocks.i, mid_block, up_blocks.i, conv_norm_out, conv_out (the fixture's
  // `intermediate.*` names without the prefix) into *sink. nullptr stops capturing.
  void capture_intermediates(std::map<std::string, torch::Tensor>* sink) { capture_ = sink; }

  // Training only: when on (and grad mode is on), each down block, the mid block and each up
  // block runs through nn/diffusion/checkpointing.h, so their activations are recomputed in the
  // backward pass instead of being kept (diffusers' enable_gradient_checkpointing, which also
  // checkpoints per block). Outputs and gradients are unchanged.
  void set_gradient_checkpointing(bool on) { checkpointing_ = on; }
  bool gradient_checkpointing() const { return checkpointing_; }

  // DeepCache (nn/diffusion/deep_cache.h): full = true is forward() that also stores in `features`
  // what enters the branch's first shallow up layer; false runs only the shallow branch and
  // takes the rest from `features`. Inference only (no gradient checkpointing, no captures).
  torch::Tensor forward_deep_cache(const torch::Tensor& sample, const torch::Tensor& timesteps,
                                   const torch::Tensor& encoder_hidden_states, const CacheBranch& branch,
                                   DeepCacheFeatures& features, bool full);

  const UNetConfig& config() const { return config_; }
  // h and w must be multiples of this for the plain x2 upsampling (others work too, via
  // explicit sizes); also the smallest resolution ratio of the network.
  std::int64_t spatial_multiple() const;

 private:
  void capture(const char* name, const torch::Tensor& t);
  // Checks the inputs; returns the time embedding and the context in the sample's dtype.
  std::pair<torch::Tensor, torch::Tensor> embed(const torch::Tensor& sample, const torch::Tensor& timesteps,
                                                const torch::Tensor& encoder_hidden_states);
  UNetConfig config_;
  std::map<std::string, torch::Tensor>* capture_ = nullptr;
  bool checkpointing_ = false;
  // Registered under diffusers names in the constructor (time_embedding, down_blocks.i, ...).
  std::shared_ptr<unet_detail::TimestepEmbeddingImpl> time_embedding_;
  std::vector<std::shared_ptr<unet_detail::DownBlockImpl>> down_blocks_;
  std::shared_ptr<unet_detail::MidBlockImpl> mid_block_;
  std::vector<std::shared_ptr<unet_detail::UpBlockImpl>> up_blocks_;
  Conv2d conv_in_{nullptr}, conv_out_{nullptr};
  GroupNorm conv_norm_out_{nullptr};
};
TORCH_MODULE(UNet2DConditionModel);

// Loads DIR (config.json + diffusion_pytorch_model[.fp16].safetensors) in `dtype` on `device`.
// required_in_channels: 0 = any; 5 = a depth UNet, 9 = an inpainting UNet; another count is
// an Error ("DIR/config.json: in_channels is 4, a depth UNet (5 input channels) is required").
UNet2DConditionModel load_unet(const std::string& dir, c10::ScalarType dtype, const c10::Device& device,
                               std::int64_t required_in_channels = 0);

}  // namespace texture::diffusion
