// The four parametrised layers the networks are built from (Conv2d, Linear, GroupNorm,
// LayerNorm), holding `weight` / `bias` under exactly PyTorch's state_dict names.
// Written here rather than taken from torch::nn because torch::nn's constructors allocate
// float32 and run the random initialisation, which for a 865 M-parameter UNet costs seconds
// and a transient float32 copy of the model; these allocate uninitialised tensors directly in
// the compute dtype and are filled by load_weights() (or by init_random_weights() for the
// random models of make-tiny-model). The forward passes are the plain ATen ops; in inference
// (no autograd, no autocast) some take faster routes measured in docs/PERFORMANCE.md.
#pragma once

#include <cstdint>

#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

namespace texture::diffusion {

// Options for new parameters: dtype (and device) of the tensors a layer allocates.
struct LayerAlloc {
  c10::ScalarType dtype = c10::kFloat;
};

class Conv2dImpl : public torch::nn::Module {
 public:
  Conv2dImpl(std::int64_t in, std::int64_t out, std::int64_t kernel, std::int64_t stride, std::int64_t padding,
             bool bias, LayerAlloc alloc);
  torch::Tensor forward(const torch::Tensor& x);
  torch::Tensor weight, bias;
  std::int64_t stride, padding;
};
TORCH_MODULE(Conv2d);

class LinearImpl : public torch::nn::Module {
 public:
  LinearImpl(std::int64_t in, std::int64_t out, bool bias, LayerAlloc alloc);
  torch::Tensor forward(const torch::Tensor& x);
  torch::Tensor weight, bias;
};
TORCH_MODULE(Linear);

// No autograd and no autocast: the state in which the layers here and the blocks built from
// them take their in-place / preallocated-output inference paths. In-place ops would overwrite
// what a backward pass needs, and autocast's mixed dtypes would be silently rounded by them.
bool plain_inference_mode();

// How often this thread took each inference fast path: the observable difference between the
// fast paths and the stock ops they replace, so tests can tell which one ran.
struct FastPathCounts {
  std::int64_t gemm_conv = 0;            // 3x3 / 1x1 convolution as im2col + GEMM
  std::int64_t inplace_bias_linear = 0;  // Linear as GEMM + in-place bias
  std::int64_t float32_norm = 0;         // bf16 / fp16 GroupNorm or LayerNorm computed in float32
};
FastPathCounts fast_path_counts();

class GroupNormImpl : public torch::nn::Module {
 public:
  GroupNormImpl(std::int64_t groups, std::int64_t channels, double eps, LayerAlloc alloc);
  torch::Tensor forward(const torch::Tensor& x);
  // silu(forward(x)), with the activation fused into the norm's float32 pass in inference.
  torch::Tensor forward_silu(const torch::Tensor& x);
  torch::Tensor weight, bias;
  std::int64_t groups;
  double eps;
};
TORCH_MODULE(GroupNorm);

class LayerNormImpl : public torch::nn::Module {
 public:
  LayerNormImpl(std::int64_t channels, double eps, LayerAlloc alloc);
  torch::Tensor forward(const torch::Tensor& x);
  torch::Tensor weight, bias;
  double eps;
};
TORCH_MODULE(LayerNorm);

// Counts the floating-point operations (2 x multiply-accumulates) of the Conv2d / Linear layers
// and attention products run on this thread while it lives, for GFLOP/s reports: exact for
// the shapes actually run, with no separate FLOP model to keep in sync with the networks.
class FlopCounter {
 public:
  FlopCounter();
  ~FlopCounter();
  FlopCounter(const FlopCounter&) = delete;
  FlopCounter& operator=(const FlopCounter&) = delete;
  double flops() const { return flops_; }
  static void add(double flops);  // no-op unless a counter is active on this thread

 private:
  double flops_ = 0;
  FlopCounter* outer_ = nullptr;
};

// PyTorch's default initialisation of every Conv2d / Linear (uniform +-1/sqrt(fan_in) for
// weight and bias) and norms (weight 1, bias 0) below `m`, from `seed`. For random models only.
void init_random_weights(torch::nn::Module& m, std::uint64_t seed);

}  // namespace texture::diffusion
