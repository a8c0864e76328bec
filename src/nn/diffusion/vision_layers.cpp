#include "nn/diffusion/vision_layers.h"

#include <cmath>
#include <map>
#include <string>

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <torch/utils.h>

namespace texture::diffusion {
namespace {
at::TensorOptions options(LayerAlloc a) { return at::TensorOptions().dtype(a.dtype); }
bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}
}  // namespace

BatchNorm2dImpl::BatchNorm2dImpl(std::int64_t channels, double eps_, LayerAlloc alloc) : eps(eps_) {
  weight = register_parameter("weight", at::empty({channels}, options(alloc)));
  bias = register_parameter("bias", at::empty({channels}, options(alloc)));
  running_mean = register_buffer("running_mean", at::empty({channels}, options(alloc)));
  running_var = register_buffer("running_var", at::empty({channels}, options(alloc)));
}

torch::Tensor BatchNorm2dImpl::forward(const torch::Tensor& x) {
  return at::batch_norm(x, weight, bias, running_mean, running_var, /*training=*/false, 0.0, eps,
                        /*cudnn_enabled=*/true);
}

DilatedConv2dImpl::DilatedConv2dImpl(std::int64_t in, std::int64_t out, std::int64_t kernel, std::int64_t dilation_,
                                     LayerAlloc alloc)
    : dilation(dilation_) {
  weight = register_parameter("weight", at::empty({out, in, kernel, kernel}, options(alloc)));
  bias = register_parameter("bias", at::empty({out}, options(alloc)));
}

torch::Tensor DilatedConv2dImpl::forward(const torch::Tensor& x) {
  const auto pad = dilation * (weight.size(2) - 1) / 2;
  auto y = at::conv2d(x, weight, bias, {1, 1}, {pad, pad}, {dilation, dilation});
  FlopCounter::add(2.0 * double(y.numel()) * double(weight.size(1) * weight.size(2) * weight.size(3)));
  return y;
}

ConvTranspose2dImpl::ConvTranspose2dImpl(std::int64_t in, std::int64_t out, std::int64_t factor_, LayerAlloc alloc)
    : factor(factor_) {
  weight = register_parameter("weight", at::empty({in, out, factor, factor}, options(alloc)));
  bias = register_parameter("bias", at::empty({out}, options(alloc)));
}

// libtorch 1.13 runs a bf16 transposed convolution only through oneDNN (x86 with AVX-512); on
// other CPUs its fallback kernel has no bf16 ("slow_conv_transpose2d_out_cpu" not implemented),
// so there the layer computes in float32 and rounds its output to bf16. Probed once, so CPUs
// with the kernel keep its exact numbers.
static bool bf16_conv_transpose_supported() {
  static const bool supported = [] {
    try {
      const auto options = at::TensorOptions().dtype(at::kBFloat16);
      at::conv_transpose2d(at::zeros({1, 1, 1, 1}, options), at::zeros({1, 1, 2, 2}, options), {}, {2, 2});
      return true;
    } catch (const c10::Error&) {
      return false;
    }
  }();
  return supported;
}

torch::Tensor ConvTranspose2dImpl::forward(const torch::Tensor& x) {
  const bool emulate = x.scalar_type() == at::kBFloat16 && !bf16_conv_transpose_supported();
  auto y = emulate
               ? at::conv_transpose2d(x.to(at::kFloat), weight.to(at::kFloat), bias.to(at::kFloat), {factor, factor})
                     .to(at::kBFloat16)
               : at::conv_transpose2d(x, weight, bias, {factor, factor});
  FlopCounter::add(2.0 * double(x.numel()) * double(weight.size(1) * factor * factor));
  return y;
}

torch::Tensor resize_bilinear(const torch::Tensor& x, std::int64_t h, std::int64_t w, bool align_corners) {
  if (x.size(2) == h && x.size(3) == w && !align_corners) return x;
  const bool low = x.scalar_type() == at::kBFloat16 || x.scalar_type() == at::kHalf;
  auto y = at::upsample_bilinear2d(low ? x.to(at::kFloat) : x, {h, w}, align_corners);
  return low ? y.to(x.scalar_type()) : y;
}

void init_random_vision_weights(torch::nn::Module& m, std::uint64_t seed) {
  torch::NoGradGuard no_grad;
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  auto fill = [&](torch::Tensor& t, auto&& draw) {
    auto tmp = at::empty(t.sizes(), at::kFloat);  // drawn in float32: values independent of dtype
    draw(tmp);
    t.copy_(tmp);
  };
  // Fan-in of a bias: that of the weight next to it.
  std::map<std::string, double> fan_in;
  for (auto& p : m.named_parameters(true)) {
    const auto& name = p.key();
    if (ends_with(name, ".weight") && p.value().dim() >= 2) {
      const auto& t = p.value();
      double f = double(t.size(1));
      for (int64_t d = 2; d < t.dim(); ++d) f *= double(t.size(d));
      fan_in[name.substr(0, name.size() - 7)] = f;
    }
  }
  for (auto& p : m.named_parameters(true)) {
    const auto& name = p.key();
    auto t = p.value();
    const std::string stem = name.substr(0, name.rfind('.') == std::string::npos ? 0 : name.rfind('.'));
    if (ends_with(name, "cls_token") || ends_with(name, "position_embeddings")) {
      fill(t, [&](at::Tensor& x) { x.normal_(0, 0.02, gen); });
    } else if (ends_with(name, ".weight") && t.dim() >= 2) {
      const double b = 1.0 / std::sqrt(fan_in[stem]);
      fill(t, [&](at::Tensor& x) { x.uniform_(-b, b, gen); });
    } else if (ends_with(name, ".weight")) {  // a norm's scale
      fill(t, [&](at::Tensor& x) { x.normal_(1.0, 0.1, gen); });
    } else if (ends_with(name, ".bias")) {
      fill(t, [&](at::Tensor& x) { x.normal_(0, 0.05, gen); });
    }
  }
  for (auto& b : m.named_buffers(true)) {
    auto t = b.value();
    if (ends_with(b.key(), "running_mean")) fill(t, [&](at::Tensor& x) { x.normal_(0, 0.1, gen); });
    if (ends_with(b.key(), "running_var")) fill(t, [&](at::Tensor& x) { x.uniform_(0.5, 1.5, gen); });
  }
}

}  // namespace texture::diffusion
