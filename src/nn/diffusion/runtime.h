// libtorch process set-up and the choice of compute device and dtype. Debian's libtorch starts
// with one intra-op thread, so every entry point that runs a network calls init_torch_runtime()
// first; the dtype names are the ones of MethodConfig::guide.dtype and of the CLI's --dtype.
#pragma once

#include <optional>
#include <string>

#include <c10/core/Device.h>
#include <c10/core/ScalarType.h>

namespace texture::diffusion {

// Sets the intra-op thread count to `threads` (0 = the number of cores this process may use)
// and returns it. Cheap to call again; later calls with 0 keep the first choice.
int init_torch_runtime(int threads = 0);

// True when this CPU runs bfloat16 matrix products natively (AVX-512 BF16 or AMX), i.e. when
// oneDNN's bf16 kernels are faster than float32 rather than emulated.
bool cpu_has_native_bf16();

// "cuda" when a CUDA device is available, else "cpu". `name` may force "cpu" or "cuda"
// ("cuda" without a device is an Error); "auto" or "" picks.
c10::Device choose_device(const std::string& name = "auto");

// "fp32" | "bf16" | "fp16" | "auto". auto: fp16 on CUDA, bf16 on a CPU with native bf16,
// else fp32. fp16 on the CPU is refused (libtorch 1.13 has no fast CPU half kernels).
c10::ScalarType parse_dtype(const std::string& name, const c10::Device& device);
std::string dtype_label(c10::ScalarType dtype);  // "fp32", "bf16", "fp16"

// Peak bytes held by libtorch's CUDA caching allocator on the current device since the start
// or the last reset, in GB (1e9); nullopt without a CUDA build of libtorch or a CUDA device.
// This is what an 8 GB card must hold (docs/PERFORMANCE.md "GPU").
std::optional<double> cuda_peak_allocated_gb();
void reset_cuda_peak_allocated();

}  // namespace texture::diffusion
