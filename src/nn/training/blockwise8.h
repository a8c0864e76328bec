// 8-bit block-wise quantization of optimizer states (Dettmers et al., "8-bit Optimizers via
// Block-wise Quantization", ICLR 2022; the bitsandbytes library): a state tensor is cut into
// blocks of kQuantBlock values, each block stores its largest magnitude (absmax, float32) and
// one byte per value, the index of the nearest entry of a 256-entry "dynamic" code map after
// division by absmax. The dynamic map spends its codes on decimal exponents (1e-6 .. 1) with
// more fraction steps at larger magnitudes, so a block keeps small values that a linear 8-bit
// code would round to zero. Torch-free: plain arrays, one block at a time (the optimizer in
// adamw8bit.h runs the blocks in parallel).
//
// Where this differs from bitsandbytes, on purpose: a positive value quantized with the
// unsigned map (Adam's second moment) never becomes 0, it keeps the smallest positive code. A
// second moment stored as 0 turns the update into m / eps, the "zero-point problem" that Li et
// al. ("Memory Efficient Optimizers with 4-bit States", NeurIPS 2023) show destabilises
// training; a too-large second moment only shrinks that element's step.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace texture::training {

inline constexpr std::int64_t kQuantBlock = 2048;  // the paper's block size (bitsandbytes' optimizers)

// bitsandbytes' create_dynamic_map(signed) with 7 exponent bits, ascending. Signed: 127
// negative and 127 positive values, 0 and 1; unsigned: 254 positive values, 0 and 1.
const std::array<float, 256>& dynamic_map(bool is_signed);
std::uint8_t zero_code(bool is_signed);  // the index of 0 in dynamic_map(is_signed)

// Quantizes x[0..n) (n <= kQuantBlock) as one block: *absmax = max |x| and codes[i] = the
// nearest map entry to x[i] * (1 / *absmax) (ties to the lower entry). An all-zero block stores
// absmax 0 and the map's zero code. With the unsigned map every x[i] must be >= 0.
void quantize_block(const float* x, std::int64_t n, bool is_signed, std::uint8_t* codes, float* absmax);
// The values back: map[codes[i]] * absmax.
void dequantize_block(const std::uint8_t* codes, std::int64_t n, bool is_signed, float absmax, float* out);

// One AdamW step (torch.optim.AdamW's update: decoupled weight decay, bias-corrected moments,
// eps added to the corrected sqrt of the second moment).
struct AdamWStep {
  float lr = 0, beta1 = 0.9f, beta2 = 0.999f, eps = 1e-8f, weight_decay = 0;
  std::int64_t step = 1;    // 1 on the first update (the bias corrections' exponent)
  float grad_scale = 1.0f;  // the gradient is grad * grad_scale (gradient clipping's coefficient)
};

// The update of n values whose moments are float32 (m, v updated in place).
void adamw_update(float* param, const float* grad, std::int64_t n, float* m, float* v, const AdamWStep& s);

// The same update of one block (n <= kQuantBlock) whose moments are stored 8-bit: the moments
// are dequantized, updated and used in float32, then quantized again with the block's new
// absmax (m with the signed map, v with the unsigned one).
void adamw_update_block8(float* param, const float* grad, std::int64_t n, std::uint8_t* m_codes, float* m_absmax,
                         std::uint8_t* v_codes, float* v_absmax, const AdamWStep& s);

}  // namespace texture::training
