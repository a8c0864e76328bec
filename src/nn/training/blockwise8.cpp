#include "nn/training/blockwise8.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <vector>

namespace texture::training {
namespace {

// bitsandbytes' create_dynamic_map (7 exponent bits, 8 bits in all), in the same float32
// arithmetic: for exponent level i = 0..6 the values 10^(i-6) * the midpoints of
// linspace(0.1, 1, n_i) with n_i = 2^i + 1 (signed, mirrored to negative) or 2^(i+1) + 1
// (unsigned), then 0 and 1, sorted.
std::array<float, 256> make_dynamic_map(bool is_signed) {
  std::vector<float> values;
  for (int i = 0; i < 7; ++i) {
    const int items = (is_signed ? (1 << i) : (1 << (i + 1))) + 1;
    // torch.linspace in float32 (its vectorised kernel, a fused multiply-add: one rounding):
    // start + step * j on the first half, end - step * (n - 1 - j) on the rest.
    std::vector<float> bounds(static_cast<std::size_t>(items));
    const float start = 0.1f, end = 1.0f, step = (end - start) / static_cast<float>(items - 1);
    for (int j = 0; j < items; ++j)
      bounds[static_cast<std::size_t>(j)] = j < items / 2 ? std::fma(step, static_cast<float>(j), start)
                                                          : std::fma(-step, static_cast<float>(items - 1 - j), end);
    const auto scale = static_cast<float>(std::pow(10.0, i - 6));
    for (int j = 0; j + 1 < items; ++j) {
      const float mean = (bounds[static_cast<std::size_t>(j)] + bounds[static_cast<std::size_t>(j) + 1]) / 2.0f;
      values.push_back(scale * mean);
      if (is_signed) values.push_back(-(scale * mean));
    }
  }
  values.push_back(0.0f);
  values.push_back(1.0f);
  std::sort(values.begin(), values.end());
  std::array<float, 256> out{};
  std::copy(values.begin(), values.end(), out.begin());
  return out;
}

// The nearest-code search: index = how many midpoints between adjacent codes lie below y. A
// table over the upper 16 bits of y's float32 pattern (sign, exponent, 7 mantissa bits) gives
// that count for the bucket's smallest value; a bucket is narrower than the gap between two
// midpoints of these maps (checked when the table is built), so one comparison finishes it:
// no search and no branch per value (the optimizer quantizes 1.7 G values a step at full size).
struct Codec {
  std::array<float, 256> map{};
  std::array<float, 256> mid{};     // mid[255] = +inf: the last code has no upper neighbour
  std::vector<std::uint8_t> start;  // 65536 entries
  std::uint8_t zero_code = 0;
  bool is_signed = false;

  explicit Codec(bool signed_map) : map(make_dynamic_map(signed_map)), start(65536), is_signed(signed_map) {
    for (int j = 0; j < 255; ++j)
      mid[static_cast<std::size_t>(j)] =
          (map[static_cast<std::size_t>(j)] + map[static_cast<std::size_t>(j) + 1]) / 2.0f;
    mid[255] = std::numeric_limits<float>::infinity();
    zero_code = static_cast<std::uint8_t>(std::find(map.begin(), map.end(), 0.0f) - map.begin());
    for (std::uint32_t key = 0; key < 65536; ++key) {
      // The bucket's smallest and largest values: low bits all zero / all one, swapped when negative.
      const bool negative = (key & 0x8000u) != 0;
      const float lowest = from_bits((key << 16) | (negative ? 0xFFFFu : 0u));
      const float highest = from_bits((key << 16) | (negative ? 0u : 0xFFFFu));
      if (std::isnan(lowest) || std::isnan(highest)) continue;
      start[key] = count_below(lowest);
      if (count_below(highest) > static_cast<unsigned>(start[key]) + 1u)
        throw std::logic_error("blockwise8: a lookup bucket spans two code midpoints");
    }
  }
  static float from_bits(std::uint32_t bits) {
    float f;
    std::memcpy(&f, &bits, sizeof(f));
    return f;
  }
  unsigned count_below(float y) const {
    return static_cast<unsigned>(std::lower_bound(mid.begin(), mid.begin() + 255, y) - mid.begin());
  }
  std::uint8_t encode(float y) const {
    std::uint32_t bits;
    std::memcpy(&bits, &y, sizeof(bits));
    unsigned j = start[bits >> 16];
    j += static_cast<unsigned>(mid[j] < y);
    if (!is_signed) j += static_cast<unsigned>(j == zero_code && y > 0);  // no zero second moment (header)
    return static_cast<std::uint8_t>(j);
  }
};

const Codec& codec(bool is_signed) {
  static const Codec signed_codec(true), unsigned_codec(false);
  return is_signed ? signed_codec : unsigned_codec;
}

}  // namespace

const std::array<float, 256>& dynamic_map(bool is_signed) { return codec(is_signed).map; }
std::uint8_t zero_code(bool is_signed) { return codec(is_signed).zero_code; }

void quantize_block(const float* x, std::int64_t n, bool is_signed, std::uint8_t* codes, float* absmax) {
  const Codec& c = codec(is_signed);
  // Eight independent running maxima: one dependency chain would cost a cycle per value.
  float lanes[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  std::int64_t i = 0;
  for (; i + 8 <= n; i += 8)
    for (int l = 0; l < 8; ++l) lanes[l] = std::max(lanes[l], std::fabs(x[i + l]));
  for (; i < n; ++i) lanes[0] = std::max(lanes[0], std::fabs(x[i]));
  const float amax = *std::max_element(lanes, lanes + 8);
  *absmax = amax;
  if (amax == 0) {
    std::fill(codes, codes + n, c.zero_code);
    return;
  }
  const float inv = 1.0f / amax;  // bitsandbytes' arithmetic: x * (1 / absmax)
  for (i = 0; i < n; ++i) codes[i] = c.encode(x[i] * inv);
}

void dequantize_block(const std::uint8_t* codes, std::int64_t n, bool is_signed, float absmax, float* out) {
  const auto& map = codec(is_signed).map;
  for (std::int64_t i = 0; i < n; ++i) out[i] = map[codes[i]] * absmax;
}

namespace {

// The step's scalars, in double as torch.optim.AdamW computes them, then float32.
struct StepScalars {
  float decay, one_minus_beta1, one_minus_beta2, beta1, beta2, step_size, bc2_sqrt, eps, grad_scale;
  explicit StepScalars(const AdamWStep& s)
      : decay(static_cast<float>(1.0 - double(s.lr) * double(s.weight_decay))),
        one_minus_beta1(static_cast<float>(1.0 - double(s.beta1))),
        one_minus_beta2(static_cast<float>(1.0 - double(s.beta2))),
        beta1(s.beta1),
        beta2(s.beta2),
        step_size(static_cast<float>(double(s.lr) / (1.0 - std::pow(double(s.beta1), double(s.step))))),
        bc2_sqrt(static_cast<float>(std::sqrt(1.0 - std::pow(double(s.beta2), double(s.step))))),
        eps(s.eps),
        grad_scale(s.grad_scale) {}
  // One element: p, m, v updated.
  void apply(float& p, float g, float& m, float& v) const {
    g = g * grad_scale;  // as clip_grad_norm_'s in-place multiply (exact for 1)
    p *= decay;
    m = m * beta1 + one_minus_beta1 * g;
    v = v * beta2 + one_minus_beta2 * (g * g);
    const float denom = std::sqrt(v) / bc2_sqrt + eps;
    p = p + (-step_size) * (m / denom);
  }
};

}  // namespace

void adamw_update(float* param, const float* grad, std::int64_t n, float* m, float* v, const AdamWStep& s) {
  const StepScalars k(s);
  for (std::int64_t i = 0; i < n; ++i) k.apply(param[i], grad[i], m[i], v[i]);
}

void adamw_update_block8(float* param, const float* grad, std::int64_t n, std::uint8_t* m_codes, float* m_absmax,
                         std::uint8_t* v_codes, float* v_absmax, const AdamWStep& s) {
  float m[kQuantBlock], v[kQuantBlock];
  n = std::min(n, kQuantBlock);
  dequantize_block(m_codes, n, true, *m_absmax, m);
  dequantize_block(v_codes, n, false, *v_absmax, v);
  adamw_update(param, grad, n, m, v, s);
  quantize_block(m, n, true, m_codes, m_absmax);
  quantize_block(v, n, false, v_codes, v_absmax);
}

}  // namespace texture::training
