// The places where the libtorch C++ API differs between the versions texture.cpp builds with:
// 1.13 (Debian, CI) and 2.x (a user's download, the GPU machine). Everything version-dependent
// goes through here, so the rest of diffusion/ is written once.
//
// - Autocast state: 2.4 replaced at::autocast::is_enabled() / set_enabled() /
//   get_autocast_gpu_dtype() ... with per-device functions (is_autocast_enabled(kCUDA), ...) and
//   made the old ones print a deprecation warning on every call.
// - Fused attention: at::scaled_dot_product_attention exists from 2.0, with the `scale`
//   argument from 2.1 (diffusers' attention needs an explicit scale).
#pragma once

#include <c10/core/ScalarType.h>
#include <torch/version.h>

#define TEXTURE_TORCH_AT_LEAST(major, minor) \
  (TORCH_VERSION_MAJOR > (major) || (TORCH_VERSION_MAJOR == (major) && TORCH_VERSION_MINOR >= (minor)))

// at::scaled_dot_product_attention(q, k, v, mask, dropout, causal, scale)
#define TEXTURE_TORCH_HAS_FUSED_ATTENTION TEXTURE_TORCH_AT_LEAST(2, 1)

namespace texture::diffusion {

// The calling thread's autocast settings for the CPU and CUDA, captured and re-applied as a
// whole (autocast state is thread-local; checkpointed recomputation and AutocastScope restore it).
struct AutocastState {
  bool cpu_enabled = false;
  bool cuda_enabled = false;
  c10::ScalarType cpu_dtype = c10::kBFloat16;
  c10::ScalarType cuda_dtype = c10::kHalf;

  static AutocastState current();
  void apply() const;
};

// True when autocast is on for the CPU or for CUDA on this thread.
bool autocast_enabled();

// "1.13.0" etc.: the libtorch this binary was compiled against.
const char* torch_version_string();

}  // namespace texture::diffusion
