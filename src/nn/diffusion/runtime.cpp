#include "nn/diffusion/runtime.h"

#include <sched.h>

#include <cpuid.h>

#include <algorithm>
#include <mutex>
#include <thread>

#include <ATen/Parallel.h>
#include <torch/cuda.h>

#include "core/error.h"
#include "core/memory.h"

#ifdef TEXTURE_WITH_CUDA
#include <c10/cuda/CUDACachingAllocator.h>
#include <c10/cuda/CUDAFunctions.h>
#endif

namespace texture::diffusion {
namespace {

int usable_cores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) == 0) {
    const int n = CPU_COUNT(&set);
    if (n > 0) return n;
  }
  return std::max(1u, std::thread::hardware_concurrency());
}

}  // namespace

int init_torch_runtime(int threads) {
  static std::mutex mutex;
  static int chosen = 0;
  std::lock_guard<std::mutex> lock(mutex);
  static const bool malloc_tuned = (keep_freed_memory_for_reuse(), true);
  (void)malloc_tuned;
  if (threads <= 0) {
    if (chosen > 0) return chosen;
    threads = usable_cores();
  }
  if (threads != chosen) at::set_num_threads(threads);
  chosen = threads;
  return chosen;
}

bool cpu_has_native_bf16() {
  // __builtin_cpu_supports checks that the OS saves the AVX-512 state; the BF16 / AMX bits
  // come from CPUID leaf 7 (sub-leaf 1 EAX bit 5: AVX512_BF16; sub-leaf 0 EDX bit 22: AMX-BF16).
  if (!__builtin_cpu_supports("avx512f")) return false;
  unsigned a = 0, b = 0, c = 0, d = 0;
  if (__get_cpuid_count(7, 1, &a, &b, &c, &d) && (a & (1u << 5))) return true;
  if (__get_cpuid_count(7, 0, &a, &b, &c, &d) && (d & (1u << 22))) return true;
  return false;
}

c10::Device choose_device(const std::string& name) {
  if (name.empty() || name == "auto") return torch::cuda::is_available() ? c10::Device(c10::kCUDA) : c10::Device(c10::kCPU);
  if (name == "cpu") return c10::Device(c10::kCPU);
  if (name == "cuda") {
    if (!torch::cuda::is_available()) fail("--device cuda: no CUDA device is available (this libtorch or machine)");
    return c10::Device(c10::kCUDA);
  }
  fail("--device " + name + ": expected auto, cpu or cuda");
}

c10::ScalarType parse_dtype(const std::string& name, const c10::Device& device) {
  if (name == "fp32") return c10::kFloat;
  if (name == "bf16") return c10::kBFloat16;
  if (name == "fp16") {
    if (device.is_cpu()) fail("dtype fp16: not supported on the CPU (use bf16 or fp32)");
    return c10::kHalf;
  }
  if (name == "auto" || name.empty()) {
    if (device.is_cuda()) return c10::kHalf;
    return cpu_has_native_bf16() ? c10::kBFloat16 : c10::kFloat;
  }
  fail("dtype " + name + ": expected fp32, bf16, fp16 or auto");
}

std::string dtype_label(c10::ScalarType dtype) {
  switch (dtype) {
    case c10::kFloat: return "fp32";
    case c10::kBFloat16: return "bf16";
    case c10::kHalf: return "fp16";
    case c10::kDouble: return "fp64";
    default: return c10::toString(dtype);
  }
}

std::optional<double> cuda_peak_allocated_gb() {
#ifdef TEXTURE_WITH_CUDA
  if (!torch::cuda::is_available()) return std::nullopt;
  namespace alloc = c10::cuda::CUDACachingAllocator;
  const auto stats = alloc::getDeviceStats(c10::cuda::current_device());
  // StatType::AGGREGATE, which moved from c10::cuda::CUDACachingAllocator to c10::CachingAllocator
  // in libtorch 2.x; it is index 0 in every version.
  constexpr std::size_t aggregate = 0;
  return double(stats.allocated_bytes[aggregate].peak) / 1e9;
#else
  return std::nullopt;
#endif
}

void reset_cuda_peak_allocated() {
#ifdef TEXTURE_WITH_CUDA
  if (torch::cuda::is_available()) c10::cuda::CUDACachingAllocator::resetPeakStats(c10::cuda::current_device());
#endif
}

}  // namespace texture::diffusion
