#include "nn/diffusion/blocks.h"

#include <ATen/ATen.h>

namespace texture::diffusion {

ResnetBlock2DImpl::ResnetBlock2DImpl(const ResnetOptions& o) : output_scale_factor_(o.output_scale_factor) {
  norm1_ = register_module("norm1", GroupNorm(o.groups, o.in_channels, o.eps, o.alloc));
  conv1_ = register_module("conv1", Conv2d(o.in_channels, o.out_channels, 3, 1, 1, true, o.alloc));
  if (o.temb_channels > 0)
    time_emb_proj_ = register_module("time_emb_proj", Linear(o.temb_channels, o.out_channels, true, o.alloc));
  norm2_ = register_module("norm2", GroupNorm(o.groups, o.out_channels, o.eps, o.alloc));
  conv2_ = register_module("conv2", Conv2d(o.out_channels, o.out_channels, 3, 1, 1, true, o.alloc));
  if (o.in_channels != o.out_channels)
    conv_shortcut_ = register_module("conv_shortcut", Conv2d(o.in_channels, o.out_channels, 1, 1, 0, true, o.alloc));
}

torch::Tensor ResnetBlock2DImpl::forward(const torch::Tensor& x, const torch::Tensor& temb) {
  // In plain inference (layers.h) the sums go in place into tensors this block just made (no
  // new allocation, no page faults of a fresh buffer); otherwise the out-of-place ops autograd
  // can record.
  const bool in_place = plain_inference_mode();
  auto h = conv1_->forward(norm1_->forward_silu(x));
  if (time_emb_proj_ && temb.defined()) {
    auto t = time_emb_proj_->forward(at::silu(temb)).unsqueeze(-1).unsqueeze(-1);
    h = in_place ? h.add_(t) : h + t;
  }
  h = conv2_->forward(norm2_->forward_silu(h));
  const auto& shortcut = conv_shortcut_ ? conv_shortcut_->forward(x) : x;
  // shortcut + h, summed in this order as diffusers does (bitwise the same either way).
  auto out = in_place ? h.add_(shortcut) : shortcut + h;
  if (output_scale_factor_ != 1.0) out = in_place ? out.div_(output_scale_factor_) : out / output_scale_factor_;
  return out;
}

Downsample2DImpl::Downsample2DImpl(std::int64_t channels, std::int64_t padding, LayerAlloc alloc)
    : padding_(padding) {
  conv_ = register_module("conv", Conv2d(channels, channels, 3, 2, padding, true, alloc));
}

torch::Tensor Downsample2DImpl::forward(const torch::Tensor& x) {
  if (padding_ == 0) return conv_->forward(at::constant_pad_nd(x, {0, 1, 0, 1}, 0));
  return conv_->forward(x);
}

Upsample2DImpl::Upsample2DImpl(std::int64_t channels, LayerAlloc alloc) {
  conv_ = register_module("conv", Conv2d(channels, channels, 3, 1, 1, true, alloc));
}

torch::Tensor Upsample2DImpl::forward(const torch::Tensor& x, const std::vector<std::int64_t>& output_size) {
  torch::Tensor up;
  if (output_size.empty())
    up = at::upsample_nearest2d(x, {x.size(2) * 2, x.size(3) * 2}, 2.0, 2.0);
  else
    up = at::upsample_nearest2d(x, output_size, c10::nullopt, c10::nullopt);
  return conv_->forward(up);
}

}  // namespace texture::diffusion
