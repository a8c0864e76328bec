// Process-wide memory allocator settings shared by every entry point (CLI, benchmarks).
#pragma once

namespace texture {

// glibc serves blocks above a (dynamic, at most 32 MB) threshold with a fresh mmap and gives
// them back on free, and trims the heap top above 128 KB; a network's activations (a 64 MB
// bf16 upsample output in the VAE decoder, 10-40 MB per UNet tensor) are then page-faulted in
// from zeroed pages on every call. Measured on one core: bf16 upsample_nearest2d of
// [1, 128, 256, 256] 290 ms with 16385 page faults, 23 ms with none once freed memory stays
// in the heap; the full-size bf16 VAE decode went from 31.4 to 8.4 cpu-s. So large blocks come
// from the heap and freed memory stays there for the next call. The price is peak RSS: the
// heap keeps its high-water mark and fragments (VAE decode 1.06 -> 1.63 GB; the UNet call
// 2.20 -> 2.22 GB), measured in docs/PERFORMANCE.md.
// The painting view's 1200x1200 buffers (masks, trimap, renders, normal equations) gain the
// same way: bunny00 render + trimap + projection 1.98 -> 0.79 s per view (docs/RENDERING.md).
// Idempotent; the CLI's main and the benchmarks call it first.
void keep_freed_memory_for_reuse();

}  // namespace texture
