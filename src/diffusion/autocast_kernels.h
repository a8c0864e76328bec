// CPU autocast support our networks need from libtorch 1.13: its autocast runs group_norm in
// the input's dtype, and the CPU group_norm kernel of 1.13 cannot take a bfloat16 input with
// float32 weights ("expected scalar type BFloat16 but found Float"), which is exactly what
// bf16 autocast over float32 master weights produces (conv2d -> bf16 -> GroupNorm). This file
// registers AutocastCPU kernels for aten::group_norm and aten::layer_norm (the same problem)
// that run them in float32, the policy PyTorch itself adopted later for norms. Written here because no libtorch 1.13 option does it.
#pragma once

#include <c10/core/Device.h>
#include <c10/core/ScalarType.h>

namespace texture::diffusion {

// Autocast for the forward passes of one training step: `compute` (bf16) on the CPU, fp16 on
// CUDA; nothing for float32. Restores the thread's previous autocast state and drops
// autocast's weight-cast cache when it ends (the weights change every step).
class AutocastScope {
 public:
  AutocastScope(const c10::Device& device, c10::ScalarType compute);
  ~AutocastScope();
  AutocastScope(const AutocastScope&) = delete;
  AutocastScope& operator=(const AutocastScope&) = delete;

 private:
  bool cpu_, gpu_;
  c10::ScalarType cpu_dtype_, gpu_dtype_;
};

// The registration is static; calling this (a no-op) from code that uses CPU autocast makes
// sure the linker keeps the registering object file from the static library.
void ensure_autocast_kernels();

}  // namespace texture::diffusion
