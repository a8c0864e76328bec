// The tiny autoencoder TAESD (madebyollin/taesd; diffusers 0.25 AutoencoderTiny): plain conv +
// ReLU residual blocks with Stable Diffusion's latent space, about 17x fewer MACs than the SD
// VAE at 512 px. Submodule names mirror diffusers' keys (encoder.layers.N.conv.0.weight, ...;
// the parameterless ReLU / Upsample entries keep their Sequential indices). Its latents are
// already the scaled SD latents (scaling_factor 1.0) and it has no posterior: encoding is
// deterministic. Loaded offline from the Hugging Face cache or a folder (--tiny-vae DIR).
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

struct TinyAutoencoderConfig {
  std::int64_t in_channels = 3;
  std::int64_t out_channels = 3;
  std::int64_t latent_channels = 4;
  std::vector<std::int64_t> encoder_block_out_channels{64, 64, 64, 64};
  std::vector<std::int64_t> decoder_block_out_channels{64, 64, 64, 64};
  std::vector<std::int64_t> num_encoder_blocks{1, 3, 3, 3};
  std::vector<std::int64_t> num_decoder_blocks{3, 3, 3, 1};
  std::int64_t upsampling_scaling_factor = 2;
  double scaling_factor = 1.0;
  double latent_magnitude = 3;
  double latent_shift = 0.5;

  // act_fn other than relu, or mismatched list lengths, are an Error naming `path`.
  static TinyAutoencoderConfig from_json(const nlohmann::json& j, const std::string& path);
  nlohmann::json to_json() const;  // a diffusers-0.25 config.json
};

namespace tiny_vae_detail {
class LayerStackImpl;
}

class TinyAutoencoderImpl : public torch::nn::Module {
 public:
  explicit TinyAutoencoderImpl(const TinyAutoencoderConfig& config, LayerAlloc alloc = {});
  // x [B, 3, H, W] in [-1, 1] -> latents [B, latent, H/f, W/f] (diffusers' encode().latents).
  torch::Tensor encode(const torch::Tensor& x);
  // latents (already divided by scaling_factor) -> image in [-1, 1] (not clamped).
  torch::Tensor decode(const torch::Tensor& z);
  double scaling_factor() const { return config_.scaling_factor; }
  std::int64_t downsample_factor() const;  // 2^(encoder blocks - 1): 8 for TAESD
  const TinyAutoencoderConfig& config() const { return config_; }

 private:
  TinyAutoencoderConfig config_;
  std::shared_ptr<tiny_vae_detail::LayerStackImpl> encoder_, decoder_;
};
TORCH_MODULE(TinyAutoencoder);

// The pipelines' use (diffusers: encode(x).latents * scaling_factor, decode(z / scaling_factor)),
// float32 in and out, the network in its own dtype and device. image01 in [0, 1];
// `intermediates` (optional) receives "image_pm1" like encode_image_latents.
torch::Tensor encode_tiny_latents(TinyAutoencoderImpl& vae, const torch::Tensor& image01,
                                  std::map<std::string, torch::Tensor>* intermediates = nullptr);
torch::Tensor decode_tiny_latents(TinyAutoencoderImpl& vae, const torch::Tensor& latents);  // -> [-1, 1]

// DIR/config.json (_class_name AutoencoderTiny) + diffusion_pytorch_model[.fp16].safetensors.
TinyAutoencoder load_tiny_autoencoder(const std::string& dir, c10::ScalarType dtype, const c10::Device& device);

// TAESD's sizes (full_size) or 8 channels everywhere (tiny), with random weights written to
// OUT_DIR as config.json + diffusion_pytorch_model.safetensors (float16 at full size).
TinyAutoencoderConfig random_tiny_autoencoder_config(bool full_size);
void make_random_tiny_autoencoder(const std::string& out_dir, bool full_size, std::uint64_t seed);

}  // namespace texture::diffusion
