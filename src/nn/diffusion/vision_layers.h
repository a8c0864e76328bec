// Layers the depth and saliency networks need beyond layers.h: BatchNorm2d in eval mode
// (U^2-Net, DPT's optional fusion BatchNorm), dilated 3x3 convolutions (U^2-Net's RSU blocks),
// the transposed convolution of DPT's reassemble stage, and bilinear resizing that stays
// exact in float32 for bfloat16 inputs. State-dict names as torch.nn's.
#pragma once

#include <cstdint>

#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include "nn/diffusion/layers.h"

namespace texture::diffusion {

// Inference-only BatchNorm2d: running statistics, no num_batches_tracked (the reference
// checkpoints do not store it).
class BatchNorm2dImpl : public torch::nn::Module {
 public:
  BatchNorm2dImpl(std::int64_t channels, double eps, LayerAlloc alloc);
  torch::Tensor forward(const torch::Tensor& x);
  torch::Tensor weight, bias, running_mean, running_var;
  double eps;
};
TORCH_MODULE(BatchNorm2d);

// Conv2d with dilation (square kernel, stride 1, padding = dilation * (k - 1) / 2 as U^2-Net).
class DilatedConv2dImpl : public torch::nn::Module {
 public:
  DilatedConv2dImpl(std::int64_t in, std::int64_t out, std::int64_t kernel, std::int64_t dilation, LayerAlloc alloc);
  torch::Tensor forward(const torch::Tensor& x);
  torch::Tensor weight, bias;
  std::int64_t dilation;
};
TORCH_MODULE(DilatedConv2d);

// ConvTranspose2d with kernel = stride, no padding (DPT's upsampling by an integer factor).
class ConvTranspose2dImpl : public torch::nn::Module {
 public:
  ConvTranspose2dImpl(std::int64_t in, std::int64_t out, std::int64_t factor, LayerAlloc alloc);
  torch::Tensor forward(const torch::Tensor& x);
  torch::Tensor weight, bias;
  std::int64_t factor;
};
TORCH_MODULE(ConvTranspose2d);

// F.interpolate(x, size=(h, w), mode="bilinear", align_corners=...); for bf16 / fp16 inputs
// computed in float32 and rounded once.
torch::Tensor resize_bilinear(const torch::Tensor& x, std::int64_t h, std::int64_t w, bool align_corners);

// Random weights for the networks of this file and layers.h alike, by tensor name and shape:
// convolution / linear weights and biases uniform +-1/sqrt(fan_in) (PyTorch's default), then,
// as the reference fixtures do, norm weights 1 + N(0, 0.1), biases N(0, 0.05), running means
// N(0, 0.1), running variances U(0.5, 1.5), cls tokens and position embeddings N(0, 0.02).
void init_random_vision_weights(torch::nn::Module& m, std::uint64_t seed);

}  // namespace texture::diffusion
