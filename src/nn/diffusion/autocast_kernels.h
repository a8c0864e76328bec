// CPU autocast support our networks need from libtorch 1.13: its autocast runs group_norm in
// the input's dtype, and the CPU group_norm kernel of 1.13 cannot take a bfloat16 input with
// float32 weights ("expected scalar type BFloat16 but found Float"), which is exactly what
// bf16 autocast over float32 master weights produces (conv2d -> bf16 -> GroupNorm). This file
// registers AutocastCPU kernels for aten::group_norm and aten::layer_norm (the same problem)
// that run them in float32, the policy PyTorch itself adopted later for norms (libtorch 2.x has
// its own, and then nothing is registered). Written here because no libtorch 1.13 option does it.
#pragma once

#include <c10/core/Device.h>
#include <c10/core/ScalarType.h>

#include "nn/diffusion/torch_compat.h"

namespace texture::diffusion {

// Autocast for the forward passes of one training step: `compute` (bf16) on the CPU, fp16 on
// CUDA; nothing for float32. Registers the CPU norm kernels first (ensure_autocast_kernels). Restores the thread's previous autocast state and drops
// autocast's weight-cast cache when it ends (the weights change every step).
class AutocastScope {
 public:
  AutocastScope(const c10::Device& device, c10::ScalarType compute);
  ~AutocastScope();
  AutocastScope(const AutocastScope&) = delete;
  AutocastScope& operator=(const AutocastScope&) = delete;

 private:
  AutocastState saved_;
};

// Registers the kernels above once per process (thread-safe; later calls do nothing). Called by
// AutocastScope; code that turns CPU autocast on by other means calls it first.
void ensure_autocast_kernels();

}  // namespace texture::diffusion
