#include "nn/diffusion/autocast_kernels.h"

#include <ATen/ATen.h>
#include <ATen/autocast_mode.h>
#include <c10/core/impl/LocalDispatchKeySet.h>
#include <ATen/core/dispatch/Dispatcher.h>
#include <torch/library.h>

#include "nn/diffusion/torch_compat.h"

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

// libtorch 2.x runs layer_norm / group_norm in float32 under CPU autocast itself (its op lists
// are shared across devices); registering ours over it would only print an "overriding a
// previously registered kernel" warning. So register where the op has no AutocastCPU kernel.
[[maybe_unused]] bool has_autocast_cpu_kernel(const char* op) {
  const auto handle = c10::Dispatcher::singleton().findOp(c10::OperatorName(op, ""));
  return handle.has_value() && handle->hasKernelForDispatchKey(c10::DispatchKey::AutocastCPU);
}

void register_norm_kernels() {
  // Kept alive for the process: destroying a Library deregisters its kernels.
  static torch::Library* library = [] {
    auto* lib = new torch::Library(torch::Library::IMPL, "aten", c10::DispatchKey::AutocastCPU, __FILE__, __LINE__);
#if TEXTURE_TORCH_AT_LEAST(2, 0)
    const bool need_group_norm = !has_autocast_cpu_kernel("aten::group_norm");
    const bool need_layer_norm = !has_autocast_cpu_kernel("aten::layer_norm");
#else
    const bool need_group_norm = true, need_layer_norm = true;
#endif
    if (need_group_norm) lib->impl("group_norm", TORCH_FN(group_norm_fp32));
    if (need_layer_norm) lib->impl("layer_norm", TORCH_FN(layer_norm_fp32));
    return lib;
  }();
  (void)library;
}

}  // namespace

void ensure_autocast_kernels() { register_norm_kernels(); }

AutocastScope::AutocastScope(const c10::Device& device, c10::ScalarType compute) : saved_(AutocastState::current()) {
  if (compute == at::kFloat) return;
  AutocastState on = saved_;
  if (device.is_cpu()) {
    ensure_autocast_kernels();
    on.cpu_enabled = true;
    on.cpu_dtype = compute;
  } else {
    on.cuda_enabled = true;
    on.cuda_dtype = compute;
  }
  on.apply();
}

AutocastScope::~AutocastScope() {
  saved_.apply();
  at::autocast::clear_cache();
}

}  // namespace texture::diffusion
