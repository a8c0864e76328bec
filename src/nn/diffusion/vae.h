// AutoencoderKL of Stable Diffusion (diffusers 0.25): encoder -> quant_conv -> diagonal
// Gaussian posterior; post_quant_conv -> decoder. Submodule names mirror diffusers' keys;
// older checkpoints' attention names (query/key/value/proj_attn, and LDM's q/k/v/proj_out
// 1x1 convs) are renamed (and squeezed) on load.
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

struct VAEConfig {
  std::int64_t in_channels = 3;
  std::int64_t out_channels = 3;
  std::int64_t latent_channels = 4;
  std::vector<std::int64_t> block_out_channels;
  std::int64_t layers_per_block = 1;
  std::int64_t norm_num_groups = 32;
  double scaling_factor = 0.18215;
  std::int64_t sample_size = 512;
  bool force_upcast = true;

  static VAEConfig from_json(const nlohmann::json& j, const std::string& path);
  nlohmann::json to_json() const;
};

// DiagonalGaussianDistribution: moments = quant_conv output, mean / logvar its halves (logvar
// clamped to [-30, 20]), std = exp(logvar / 2).
struct Posterior {
  torch::Tensor moments, mean, logvar, std;
  torch::Tensor sample(const torch::Tensor& noise) const { return mean + std * noise; }
};

namespace vae_detail {
class EncoderImpl;
class DecoderImpl;
}  // namespace vae_detail

class AutoencoderKLImpl : public torch::nn::Module {
 public:
  explicit AutoencoderKLImpl(const VAEConfig& config, LayerAlloc alloc = {});

  // x [B, in_channels, H, W] in [-1, 1]; H, W multiples of downsample_factor().
  Posterior encode(const torch::Tensor& x);
  // z [B, latent_channels, h, w] (already divided by scaling_factor) -> image, not clamped.
  torch::Tensor decode(const torch::Tensor& z);

  double scaling_factor() const { return config_.scaling_factor; }
  std::int64_t downsample_factor() const;  // 2^(blocks - 1): 8 for SD
  const VAEConfig& config() const { return config_; }

  // Captures encoder.down_blocks.i, encoder.mid_block, encoder.conv_out, quant_conv,
  // post_quant_conv, decoder.conv_in, decoder.mid_block, decoder.up_blocks.i (fixture names).
  void capture_intermediates(std::map<std::string, torch::Tensor>* sink) { capture_ = sink; }

 private:
  VAEConfig config_;
  std::map<std::string, torch::Tensor>* capture_ = nullptr;
  std::shared_ptr<vae_detail::EncoderImpl> encoder_;
  std::shared_ptr<vae_detail::DecoderImpl> decoder_;
  Conv2d quant_conv_{nullptr}, post_quant_conv_{nullptr};
};
TORCH_MODULE(AutoencoderKL);

// Maps an older VAE checkpoint name to the diffusers 0.25 name ("" keeps none): the
// mid-block attention's query/key/value/proj_attn and q/k/v/proj_out -> to_q/to_k/to_v/to_out.0,
// and norm -> group_norm. Other names pass through unchanged.
std::string vae_legacy_name(const std::string& name);

AutoencoderKL load_vae(const std::string& dir, c10::ScalarType dtype, const c10::Device& device);

}  // namespace texture::diffusion
