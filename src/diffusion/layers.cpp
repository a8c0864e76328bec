#include "diffusion/layers.h"

#include <cmath>

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <torch/nn/module.h>
#include <torch/utils.h>

namespace texture::diffusion {
namespace {
thread_local FlopCounter* t_counter = nullptr;
at::TensorOptions options(LayerAlloc a) { return at::TensorOptions().dtype(a.dtype); }
}  // namespace

Conv2dImpl::Conv2dImpl(std::int64_t in, std::int64_t out, std::int64_t kernel, std::int64_t stride_,
                       std::int64_t padding_, bool with_bias, LayerAlloc alloc)
    : stride(stride_), padding(padding_) {
  weight = register_parameter("weight", at::empty({out, in, kernel, kernel}, options(alloc)));
  if (with_bias) bias = register_parameter("bias", at::empty({out}, options(alloc)));
}

torch::Tensor Conv2dImpl::forward(const torch::Tensor& x) {
  auto y = at::conv2d(x, weight, bias, {stride, stride}, {padding, padding});
  if (t_counter) FlopCounter::add(2.0 * double(y.numel()) * double(weight.size(1) * weight.size(2) * weight.size(3)));
  return y;
}

LinearImpl::LinearImpl(std::int64_t in, std::int64_t out, bool with_bias, LayerAlloc alloc) {
  weight = register_parameter("weight", at::empty({out, in}, options(alloc)));
  if (with_bias) bias = register_parameter("bias", at::empty({out}, options(alloc)));
}

torch::Tensor LinearImpl::forward(const torch::Tensor& x) {
  auto y = at::linear(x, weight, bias);
  if (t_counter) FlopCounter::add(2.0 * double(y.numel()) * double(weight.size(1)));
  return y;
}

GroupNormImpl::GroupNormImpl(std::int64_t groups_, std::int64_t channels, double eps_, LayerAlloc alloc)
    : groups(groups_), eps(eps_) {
  weight = register_parameter("weight", at::empty({channels}, options(alloc)));
  bias = register_parameter("bias", at::empty({channels}, options(alloc)));
}

torch::Tensor GroupNormImpl::forward(const torch::Tensor& x) {
  return at::group_norm(x, groups, weight, bias, eps, /*cudnn_enabled=*/true);
}

LayerNormImpl::LayerNormImpl(std::int64_t channels, double eps_, LayerAlloc alloc) : eps(eps_) {
  weight = register_parameter("weight", at::empty({channels}, options(alloc)));
  bias = register_parameter("bias", at::empty({channels}, options(alloc)));
}

torch::Tensor LayerNormImpl::forward(const torch::Tensor& x) {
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
