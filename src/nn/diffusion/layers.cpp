#include "nn/diffusion/layers.h"

#include <cmath>

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <torch/nn/module.h>
#include <torch/utils.h>

#include "nn/diffusion/torch_compat.h"

namespace texture::diffusion {
namespace {
thread_local FlopCounter* t_counter = nullptr;
thread_local FastPathCounts t_fast_paths;
at::TensorOptions options(LayerAlloc a) { return at::TensorOptions().dtype(a.dtype); }
}  // namespace

Conv2dImpl::Conv2dImpl(std::int64_t in, std::int64_t out, std::int64_t kernel, std::int64_t stride_,
                       std::int64_t padding_, bool with_bias, LayerAlloc alloc)
    : stride(stride_), padding(padding_) {
  weight = register_parameter("weight", at::empty({out, in, kernel, kernel}, options(alloc)));
  if (with_bias) bias = register_parameter("bias", at::empty({out}, options(alloc)));
}

FastPathCounts fast_path_counts() { return t_fast_paths; }

bool plain_inference_mode() {
  return !at::GradMode::is_enabled() && !autocast_enabled();
}

namespace {

// The fast inference paths below are plain ATen ops too, but they write into preallocated
// outputs (mm_out, add_), which autograd cannot record, and they assume one dtype throughout,
// which CPU autocast does not guarantee. Training and autocast take the stock ops.
bool plain_inference_linear(const torch::Tensor& x, const torch::Tensor& weight) {
  return plain_inference_mode() && x.device().is_cpu() && x.scalar_type() == weight.scalar_type();
}
bool plain_inference(const torch::Tensor& x, const torch::Tensor& weight) {
  return plain_inference_linear(x, weight) && x.dim() == 4;
}

// Output positions (batch x height x width) up to which a 3x3 convolution runs faster as
// im2col + one GEMM per sample than through oneDNN's convolution. libtorch 1.13 hands
// oneDNN the weight in PyTorch's OIHW layout and oneDNN reorders it into its blocked layout
// on every call; at SD2's 8x8 and 16x16 levels (1280-2560 channels, batch 2) that reorder
// costs several times the arithmetic (2560->1280 at 8x8: 276 ms via conv2d, 37 ms via
// im2col + mm, bf16, one core; 1280->1280 at 16x16: 73 vs 65 ms; 320->320 at 64x64: 45 vs
// 272 ms, so large maps keep oneDNN). docs/PERFORMANCE.md has the measurements.
constexpr std::int64_t kGemmConvMaxPositions = 512;

// y[n] = W [O, C*k*k] @ cols[n] [C*k*k, L] (+ bias), NCHW output, one 2-D GEMM per sample:
// 2-D bf16 GEMMs reach oneDNN's matmul, batched ones do not (attention.h).
torch::Tensor conv_as_gemm(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                           std::int64_t stride, std::int64_t padding) {
  const auto N = x.size(0), O = weight.size(0), k = weight.size(2);
  const auto Ho = (x.size(2) + 2 * padding - k) / stride + 1, Wo = (x.size(3) + 2 * padding - k) / stride + 1;
  const auto w2 = weight.reshape({O, -1});
  const auto xc = x.contiguous();
  const bool pointwise = k == 1 && stride == 1 && padding == 0;
  const auto cols = pointwise ? xc.view({N, x.size(1), Ho * Wo})
                              : at::im2col(xc, {k, k}, {1, 1}, {padding, padding}, {stride, stride});
  auto y = at::empty({N, O, Ho * Wo}, x.options());
  for (std::int64_t n = 0; n < N; ++n) {
    auto yn = y.select(0, n);
    at::mm_out(yn, w2, cols.select(0, n));
  }
  if (bias.defined()) y.add_(bias.view({1, O, 1}));
  return y.view({N, O, Ho, Wo});
}

}  // namespace

torch::Tensor Conv2dImpl::forward(const torch::Tensor& x) {
  torch::Tensor y;
  const bool square = weight.size(2) == weight.size(3);
  if (square && plain_inference(x, weight)) {
    const auto k = weight.size(2);
    const auto Ho = (x.size(2) + 2 * padding - k) / stride + 1, Wo = (x.size(3) + 2 * padding - k) / stride + 1;
    if (x.size(0) * Ho * Wo <= kGemmConvMaxPositions) {
      y = conv_as_gemm(x, weight, bias, stride, padding);
      ++t_fast_paths.gemm_conv;
    }
  }
  if (!y.defined()) y = at::conv2d(x, weight, bias, {stride, stride}, {padding, padding});
  if (t_counter) FlopCounter::add(2.0 * double(y.numel()) * double(weight.size(1) * weight.size(2) * weight.size(3)));
  return y;
}

LinearImpl::LinearImpl(std::int64_t in, std::int64_t out, bool with_bias, LayerAlloc alloc) {
  weight = register_parameter("weight", at::empty({out, in}, options(alloc)));
  if (with_bias) bias = register_parameter("bias", at::empty({out}, options(alloc)));
}

torch::Tensor LinearImpl::forward(const torch::Tensor& x) {
  torch::Tensor y;
  if (bias.defined() && x.dim() >= 2 && plain_inference_linear(x, weight)) {
    // at::linear with a bias runs addmm, which first copies the broadcast bias into every
    // output row through a strided bf16 copy (~4 % of a bf16 UNet call, profiled), then
    // accumulates the product onto it. The product alone and an in-place broadcast add are
    // two vectorised passes instead.
    auto sizes = x.sizes().vec();
    sizes.back() = weight.size(0);
    y = at::mm(x.reshape({-1, x.size(-1)}), weight.t()).add_(bias).view(sizes);
    ++t_fast_paths.inplace_bias_linear;
  } else {
    y = at::linear(x, weight, bias);
  }
  if (t_counter) FlopCounter::add(2.0 * double(y.numel()) * double(weight.size(1)));
  return y;
}

GroupNormImpl::GroupNormImpl(std::int64_t groups_, std::int64_t channels, double eps_, LayerAlloc alloc)
    : groups(groups_), eps(eps_) {
  weight = register_parameter("weight", at::empty({channels}, options(alloc)));
  bias = register_parameter("bias", at::empty({channels}, options(alloc)));
}

namespace {

// libtorch 1.13's CPU GroupNorm / LayerNorm / SiLU kernels have no vectorised bfloat16 path:
// measured on one core, bf16 group_norm of [2, 320, 64, 64] takes 35.7 ms and the float32 one
// 1.7 ms; silu 8.9 vs ~1 ms. In bf16 inference the norms therefore run in float32 between
// two (vectorised) conversions, which is also the more accurate order (statistics and the
// activation in float32, one rounding at the end).
bool low_precision_inference(const torch::Tensor& x, const torch::Tensor& weight) {
  const bool yes =
      plain_inference_linear(x, weight) && (x.scalar_type() == at::kBFloat16 || x.scalar_type() == at::kHalf);
  if (yes) ++t_fast_paths.float32_norm;
  return yes;
}

// group_norm of x in float32 (the caller rounds back to x's dtype).
torch::Tensor group_norm_float32(const GroupNormImpl& n, const torch::Tensor& x) {
  return at::group_norm(x.to(at::kFloat), n.groups, n.weight.to(at::kFloat), n.bias.to(at::kFloat), n.eps, true);
}

}  // namespace

torch::Tensor GroupNormImpl::forward(const torch::Tensor& x) {
  if (low_precision_inference(x, weight)) return group_norm_float32(*this, x).to(x.scalar_type());
  return at::group_norm(x, groups, weight, bias, eps, /*cudnn_enabled=*/true);
}

torch::Tensor GroupNormImpl::forward_silu(const torch::Tensor& x) {
  if (low_precision_inference(x, weight)) {
    auto y = group_norm_float32(*this, x);
    return at::silu_(y).to(x.scalar_type());
  }
  if (plain_inference_mode()) {
    auto y = at::group_norm(x, groups, weight, bias, eps, true);
    return at::silu_(y);  // a fresh tensor: in place saves an allocation
  }
  return at::silu(at::group_norm(x, groups, weight, bias, eps, /*cudnn_enabled=*/true));
}

LayerNormImpl::LayerNormImpl(std::int64_t channels, double eps_, LayerAlloc alloc) : eps(eps_) {
  weight = register_parameter("weight", at::empty({channels}, options(alloc)));
  bias = register_parameter("bias", at::empty({channels}, options(alloc)));
}

torch::Tensor LayerNormImpl::forward(const torch::Tensor& x) {
  if (low_precision_inference(x, weight))
    return at::layer_norm(x.to(at::kFloat), {weight.size(0)}, weight.to(at::kFloat), bias.to(at::kFloat), eps, true)
        .to(x.scalar_type());
  return at::layer_norm(x, {weight.size(0)}, weight, bias, eps, /*cudnn_enable=*/true);
}

FlopCounter::FlopCounter() : outer_(t_counter) { t_counter = this; }
FlopCounter::~FlopCounter() {
  t_counter = outer_;
  if (outer_) outer_->flops_ += flops_;
}
void FlopCounter::add(double flops) {
  if (t_counter) t_counter->flops_ += flops;
}

void init_random_weights(torch::nn::Module& root, std::uint64_t seed) {
  torch::NoGradGuard no_grad;
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  auto uniform = [&](torch::Tensor& t, double bound) {
    if (!t.defined()) return;
    // Drawn in float32 on the CPU and copied, so the values do not depend on the dtype.
    auto tmp = at::empty(t.sizes(), at::kFloat);
    tmp.uniform_(-bound, bound, gen);
    t.copy_(tmp);
  };
  // include_self=false: modules() cannot return a root that does not live in a shared_ptr.
  std::vector<torch::nn::Module*> all{&root};
  for (const auto& m : root.modules(/*include_self=*/false)) all.push_back(m.get());
  for (torch::nn::Module* m : all) {
    if (auto* c = m->as<Conv2dImpl>()) {
      const double fan_in = double(c->weight.size(1) * c->weight.size(2) * c->weight.size(3));
      uniform(c->weight, 1.0 / std::sqrt(fan_in));
      uniform(c->bias, 1.0 / std::sqrt(fan_in));
    } else if (auto* l = m->as<LinearImpl>()) {
      const double fan_in = double(l->weight.size(1));
      uniform(l->weight, 1.0 / std::sqrt(fan_in));
      uniform(l->bias, 1.0 / std::sqrt(fan_in));
    } else if (auto* g = m->as<GroupNormImpl>()) {
      g->weight.fill_(1.0);
      g->bias.zero_();
    } else if (auto* n = m->as<LayerNormImpl>()) {
      n->weight.fill_(1.0);
      n->bias.zero_();
    }
  }
}

}  // namespace texture::diffusion
