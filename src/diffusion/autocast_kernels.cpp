#include "diffusion/autocast_kernels.h"

#include <ATen/ATen.h>
#include <ATen/autocast_mode.h>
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

AutocastScope::AutocastScope(const c10::Device& device, c10::ScalarType compute)
    : cpu_(at::autocast::is_cpu_enabled()),
      gpu_(at::autocast::is_enabled()),
      cpu_dtype_(at::autocast::get_autocast_cpu_dtype()),
      gpu_dtype_(at::autocast::get_autocast_gpu_dtype()) {
  if (compute == at::kFloat) return;
  if (device.is_cpu()) {
    at::autocast::set_autocast_cpu_dtype(compute);
    at::autocast::set_cpu_enabled(true);
  } else {
    at::autocast::set_autocast_gpu_dtype(compute);
    at::autocast::set_enabled(true);
  }
}

AutocastScope::~AutocastScope() {
  at::autocast::set_cpu_enabled(cpu_);
  at::autocast::set_enabled(gpu_);
  at::autocast::set_autocast_cpu_dtype(cpu_dtype_);
  at::autocast::set_autocast_gpu_dtype(gpu_dtype_);
  at::autocast::clear_cache();
}

}  // namespace texture::diffusion
