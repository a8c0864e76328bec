// The building blocks the UNet and the VAE share (diffusers.models.resnet): ResnetBlock2D,
// Downsample2D and Upsample2D, with diffusers' submodule names (norm1, conv1, time_emb_proj,
// norm2, conv2, conv_shortcut; conv).
#pragma once

#include <cstdint>
#include <vector>

#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include "nn/diffusion/layers.h"

namespace texture::diffusion {

struct ResnetOptions {
  std::int64_t in_channels = 0;
  std::int64_t out_channels = 0;
  std::int64_t temb_channels = 0;  // 0: no time embedding (VAE)
  std::int64_t groups = 32;
  double eps = 1e-5;
  double output_scale_factor = 1.0;
  LayerAlloc alloc;
};

// h = conv1(silu(norm1(x))) [+ time_emb_proj(silu(temb))]; h = conv2(silu(norm2(h)));
// (shortcut(x) + h) / output_scale_factor. The time term is added after conv1 ("default").
class ResnetBlock2DImpl : public torch::nn::Module {
 public:
  explicit ResnetBlock2DImpl(const ResnetOptions& o);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& temb = {});

 private:
  double output_scale_factor_;
  GroupNorm norm1_{nullptr}, norm2_{nullptr};
  Conv2d conv1_{nullptr}, conv2_{nullptr}, conv_shortcut_{nullptr};
  Linear time_emb_proj_{nullptr};
};
TORCH_MODULE(ResnetBlock2D);

// 3x3 stride-2 conv. padding >= 1: symmetric (UNet: 1); padding 0: the VAE's asymmetric
// zero pad (right and bottom by one) first.
class Downsample2DImpl : public torch::nn::Module {
 public:
  Downsample2DImpl(std::int64_t channels, std::int64_t padding, LayerAlloc alloc);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  std::int64_t padding_;
  Conv2d conv_{nullptr};
};
TORCH_MODULE(Downsample2D);

// Nearest-neighbour x2 (or to an explicit size, as diffusers does for latents that are not a
// multiple of the overall up factor) then a 3x3 conv.
class Upsample2DImpl : public torch::nn::Module {
 public:
  Upsample2DImpl(std::int64_t channels, LayerAlloc alloc);
  torch::Tensor forward(const torch::Tensor& x, const std::vector<std::int64_t>& output_size = {});

 private:
  Conv2d conv_{nullptr};
};
TORCH_MODULE(Upsample2D);

}  // namespace texture::diffusion
