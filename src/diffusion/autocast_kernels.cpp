#include "diffusion/autocast_kernels.h"

#include <ATen/ATen.h>
#include <c10/core/impl/LocalDispatchKeySet.h>
#include <torch/library.h>

namespace texture::diffusion {
namespace {

at::Tensor group_norm_fp32(const at::Tensor& input, int64_t num_groups, const c10::optional<at::Tensor>& weight,
                           const c10::optional<at::Tensor>& bias, double eps, bool cudnn_enabled) {
  c10::impl::ExcludeDispatchKeyGuard no_autocast(c10::DispatchKey::AutocastCPU);
  auto f32 = [](const c10::optional<at::Tensor>& t) -> c10::optional<at::Tensor> {
    if (!t.has_value() || !t->defined()) return t;
    return t->scalar_type() == at::kFloat ? *t : t->to(at::kFloat);
  };
  const at::Tensor x = input.scalar_type() == at::kFloat ? input : input.to(at::kFloat);
  return at::group_norm(x, num_groups, f32(weight), f32(bias), eps, cudnn_enabled);
}

at::Tensor layer_norm_fp32(const at::Tensor& input, at::IntArrayRef normalized_shape,
                           const c10::optional<at::Tensor>& weight, const c10::optional<at::Tensor>& bias, double eps,
                           bool cudnn_enable) {
  c10::impl::ExcludeDispatchKeyGuard no_autocast(c10::DispatchKey::AutocastCPU);
  auto f32 = [](const c10::optional<at::Tensor>& t) -> c10::optional<at::Tensor> {
    if (!t.has_value() || !t->defined()) return t;
    return t->scalar_type() == at::kFloat ? *t : t->to(at::kFloat);
  };
  const at::Tensor x = input.scalar_type() == at::kFloat ? input : input.to(at::kFloat);
  return at::layer_norm(x, normalized_shape, f32(weight), f32(bias), eps, cudnn_enable);
}

TORCH_LIBRARY_IMPL(aten, AutocastCPU, m) {
  m.impl("group_norm", TORCH_FN(group_norm_fp32));
  m.impl("layer_norm", TORCH_FN(layer_norm_fp32));
}

}  // namespace

void ensure_autocast_kernels() {}

}  // namespace texture::diffusion
