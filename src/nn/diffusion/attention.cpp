#include "nn/diffusion/attention.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <torch/nn/modules/container/modulelist.h>
#include <torch/utils.h>

#include "core/error.h"
#include "nn/diffusion/torch_compat.h"

namespace texture::diffusion {
namespace {

std::atomic<std::int64_t> g_query_block{0};
std::atomic<std::int64_t> g_key_block{0};
std::atomic<bool> g_stock_softmax{false};
std::atomic<std::int64_t> g_own_softmax_rows{0};

// Measured on the 2-core AVX-512 BF16 development machine (docs/PERFORMANCE.md, bench
// `attention`): with a whole key row per tile the score tile of 256 queries x 4096 keys is
// 2 MB in bf16 / 4 MB in float32, which still sits in cache, and one exact softmax pass per
// tile beats the online rescaling of smaller key blocks.
constexpr std::int64_t kDefaultQueryBlock = 256;
constexpr std::int64_t kDefaultKeyBlock = 4096;
// Below this many score elements per head the reference path is as fast and bit-faithful.
constexpr std::int64_t kTiledMinScores = 256 * 256;

void check_shapes(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v, std::int64_t heads) {
  if (q.dim() != 3 || k.dim() != 3 || v.dim() != 3)
    fail("attention: q, k, v must be [B, N, C] (got " + std::to_string(q.dim()) + "-D, " +
         std::to_string(k.dim()) + "-D, " + std::to_string(v.dim()) + "-D)");
  if (heads <= 0 || q.size(2) % heads != 0)
    fail("attention: " + std::to_string(q.size(2)) + " channels do not split into " + std::to_string(heads) +
         " heads");
  if (k.size(0) != q.size(0) || v.size(0) != q.size(0) || k.size(1) != v.size(1) || k.size(2) != q.size(2) ||
      v.size(2) != q.size(2))
    fail("attention: q, k, v shapes do not match");
}

// ---- bf16 row softmax --------------------------------------------------------------------
// Written here because libtorch 1.13's CPU softmax has no vectorised bfloat16 path: 1.34 ms
// for one [256, 4096] score tile on one core, more than the two GEMMs around it together
// (docs/PERFORMANCE.md), and Sleef, which ATen vectorises exp with, ships no headers here.
// One row at a time through a float32 row buffer that stays in L1: max, exp and sum,
// then the normalised probabilities rounded once to bf16, as at::softmax rounds them.

// Everything is written out inside the loops (no helper calls) so that GCC vectorises them:
// fast-math (for the max / sum reductions; the inputs are finite) on this function only, and
// a clone per instruction set chosen at load time. exp(x) for x <= 0 (scores minus the row
// max) to float32 rounding: Cody-Waite reduction x = n ln2 + r, |r| <= ln2/2, Cephes'
// degree-5 polynomial for exp(r), 2^n through the exponent bits; below -87 it is ~0.
__attribute__((target_clones("avx512f", "avx2", "default"), optimize("O3", "fast-math")))
void softmax_rows_bf16(std::uint16_t* data, std::int64_t rows, std::int64_t cols, float* buf) {
  for (std::int64_t i = 0; i < rows; ++i) {
    std::uint16_t* row = data + i * cols;
    float m = -3.0e38f;
    for (std::int64_t j = 0; j < cols; ++j) {
      const float v = __builtin_bit_cast(float, std::uint32_t(row[j]) << 16);  // bf16 -> float32
      buf[j] = v;
      m = v > m ? v : m;
    }
    float sum = 0;
    for (std::int64_t j = 0; j < cols; ++j) {
      float x = buf[j] - m;
      x = x < -87.0f ? -87.0f : x;
      const float n = __builtin_floorf(x * 1.44269504088896341f + 0.5f);
      float r = x - n * 0.693359375f;
      r = r - n * -2.12194440e-4f;
      float p = 1.9875691500e-4f;
      p = p * r + 1.3981999507e-3f;
      p = p * r + 8.3334519073e-3f;
      p = p * r + 4.1665795894e-2f;
      p = p * r + 1.6666665459e-1f;
      p = p * r + 5.0000001201e-1f;
      p = p * r * r + r + 1.0f;
      const float e = p * __builtin_bit_cast(float, (std::int32_t(n) + 127) << 23);
      buf[j] = e;
      sum += e;
    }
    const float inv = 1.0f / sum;
    for (std::int64_t j = 0; j < cols; ++j) {  // float32 -> bf16, round to nearest even
      const std::uint32_t u = __builtin_bit_cast(std::uint32_t, buf[j] * inv);
      row[j] = std::uint16_t((u + 0x7FFFu + ((u >> 16) & 1u)) >> 16);
    }
  }
}

// In place on a contiguous [rows, cols] bf16 score tile of finite values.
void softmax_rows_inplace(torch::Tensor& s, std::vector<float>& buf) {
  buf.resize(std::size_t(s.size(1)));
  g_own_softmax_rows.fetch_add(s.size(0), std::memory_order_relaxed);
  softmax_rows_bf16(reinterpret_cast<std::uint16_t*>(s.data_ptr<at::BFloat16>()), s.size(0), s.size(1), buf.data());
}

// [B, N, H*D] -> [B*H, N, D], diffusers' head_to_batch_dim.
torch::Tensor to_heads(const torch::Tensor& x, std::int64_t heads) {
  const auto B = x.size(0), N = x.size(1), D = x.size(2) / heads;
  return x.reshape({B, N, heads, D}).permute({0, 2, 1, 3}).reshape({B * heads, N, D});
}

}  // namespace

torch::Tensor attention_reference(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                                  std::int64_t heads, double scale, bool upcast_softmax) {
  check_shapes(q, k, v, heads);
  const auto B = q.size(0), Nq = q.size(1), C = q.size(2), D = C / heads;
  auto qh = to_heads(q, heads), kh = to_heads(k, heads), vh = to_heads(v, heads);
  // diffusers: baddbmm(empty, q, k^T, beta=0, alpha=scale); the fixtures used a zero buffer
  // with beta=1, which is the same scale * (q k^T).
  auto scores = at::baddbmm(at::zeros({qh.size(0), Nq, kh.size(1)}, qh.options()), qh, kh.transpose(1, 2),
                            /*beta=*/1, /*alpha=*/scale);
  if (upcast_softmax) scores = scores.to(at::kFloat);
  auto probs = scores.softmax(-1).to(vh.scalar_type());
  auto out = at::bmm(probs, vh);
  return out.reshape({B, heads, Nq, D}).permute({0, 2, 1, 3}).reshape({B, Nq, C});
}

torch::Tensor attention_tiled(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                              std::int64_t heads, double scale, AttentionTiling tiling) {
  check_shapes(q, k, v, heads);
  // In-place running statistics: not differentiable; attention() never sends autograd here.
  torch::NoGradGuard no_grad;
  const auto B = q.size(0), Nq = q.size(1), Nk = k.size(1), C = q.size(2), D = C / heads;
  const auto dtype = q.scalar_type();
  const std::int64_t qb = std::max<std::int64_t>(1, tiling.query_block > 0 ? tiling.query_block : kDefaultQueryBlock);
  const std::int64_t kb = std::max<std::int64_t>(1, tiling.key_block > 0 ? tiling.key_block : kDefaultKeyBlock);

  // The scale goes into q once, in the same pass that makes q head-major (the product is
  // formed in float32 and rounded to the compute dtype once), so the tiles need no extra pass
  // over the scores.
  // The fused pass holds the scale in the compute dtype, so it is taken only where that is
  // exact (SD2's 1/sqrt(64)); otherwise the product goes through float32 first.
  const auto scale_t = at::scalar_tensor(scale, at::kDouble);
  const bool exact_scale = scale_t.to(dtype).item<double>() == scale;
  const auto q_heads = q.reshape({B, Nq, heads, D}).permute({0, 2, 1, 3});
  auto qh = at::empty({B, heads, Nq, D}, q.options());  // [B, H, Nq, D]
  if (exact_scale)
    at::mul_out(qh, q_heads, scale_t);
  else
    qh.copy_(q_heads.to(at::kFloat) * scale);
  // Per-head contiguous operands so every product below is a plain 2-D GEMM (oneDNN for bf16).
  auto kt = k.reshape({B, Nk, heads, D}).permute({0, 2, 3, 1}).contiguous();  // [B, H, D, Nk]
  auto vh = v.reshape({B, Nk, heads, D}).permute({0, 2, 1, 3}).contiguous();  // [B, H, Nk, D]
  auto out = at::empty({B, Nq, heads, D}, q.options());

  const std::int64_t q_tiles = (Nq + qb - 1) / qb;
  const std::int64_t tasks = B * heads * q_tiles;
  // One tile per task; the ATen ops inside run single-threaded (nested parallel regions are
  // serial), so the two cores work on independent tiles with no synchronisation per op.
  // Not for float32: its GEMMs go to OpenBLAS (pthreads build on Debian), whose own thread
  // pool serialises callers from several threads, so there the tiles run one after the other
  // and each GEMM and softmax uses every core itself.
  const std::int64_t grain = dtype == at::kFloat || dtype == at::kDouble ? tasks : 1;
  const bool own_softmax = dtype == at::kBFloat16 && q.device().is_cpu() && !tiling.stock_softmax;
  at::parallel_for(0, tasks, grain, [&](std::int64_t begin, std::int64_t end) {
    std::vector<float> row_buffer;
    for (std::int64_t task = begin; task < end; ++task) {
      const std::int64_t b = task / (heads * q_tiles);
      const std::int64_t h = (task / q_tiles) % heads;
      const std::int64_t q0 = (task % q_tiles) * qb;
      const std::int64_t rows = std::min(qb, Nq - q0);
      auto q_tile = qh[b][h].narrow(0, q0, rows);
      auto k_head = kt[b][h];
      auto v_head = vh[b][h];
      torch::Tensor o;
      if (kb >= Nk) {
        // One exact pass: softmax over the whole key row of this tile (float32 internally).
        auto p = at::mm(q_tile, k_head);
        if (own_softmax && p.is_contiguous())
          softmax_rows_inplace(p, row_buffer);
        else
          p = at::softmax(p, -1);
        o = at::mm(p, v_head);
      } else {
        // Online softmax over key blocks: running row max m, row sum l, float32 accumulator.
        auto m = at::full({rows, 1}, -std::numeric_limits<float>::infinity(), q.options().dtype(at::kFloat));
        auto l = at::zeros({rows, 1}, m.options());
        auto acc = at::zeros({rows, D}, m.options());
        for (std::int64_t k0 = 0; k0 < Nk; k0 += kb) {
          const std::int64_t cols = std::min(kb, Nk - k0);
          auto s = at::mm(q_tile, k_head.narrow(1, k0, cols)).to(at::kFloat);
          auto m_new = at::maximum(m, std::get<0>(s.max(-1, /*keepdim=*/true)));
          s.sub_(m_new).exp_();
          auto correction = (m - m_new).exp_();
          l.mul_(correction).add_(s.sum(-1, /*keepdim=*/true));
          acc.mul_(correction).add_(at::mm(s.to(dtype), v_head.narrow(0, k0, cols)));
          m = m_new;
        }
        o = acc.div_(l);
      }
      out[b].narrow(0, q0, rows).select(1, h).copy_(o);
    }
  });
  return out.view({B, Nq, C});
}

#if TEXTURE_TORCH_HAS_FUSED_ATTENTION
static torch::Tensor attention_fused(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                              std::int64_t heads, double scale) {
  const auto B = q.size(0), Nq = q.size(1), Nk = k.size(1), C = q.size(2), D = C / heads;
  const auto qh = q.view({B, Nq, heads, D}).transpose(1, 2);
  const auto kh = k.view({B, Nk, heads, D}).transpose(1, 2);
  const auto vh = v.view({B, Nk, heads, D}).transpose(1, 2);
  const auto o = at::scaled_dot_product_attention(qh, kh, vh, /*attn_mask=*/{}, /*dropout_p=*/0.0,
                                                  /*is_causal=*/false, /*scale=*/scale);
  return o.transpose(1, 2).reshape({B, Nq, C});
}
#endif

torch::Tensor attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                        std::int64_t heads, double scale, bool upcast_softmax) {
  const bool recording = at::GradMode::is_enabled() && (q.requires_grad() || k.requires_grad() || v.requires_grad());
  FlopCounter::add(4.0 * double(q.size(0)) * double(q.size(1)) * double(k.size(1)) * double(q.size(2)));
  if (q.is_cuda()) {
    // On a GPU the tiles' host-side loop would dominate; the fused kernel (flash / memory-
    // efficient, softmax accumulated in float32, autograd included) where libtorch has one.
#if TEXTURE_TORCH_HAS_FUSED_ATTENTION
    if (q.size(2) % heads == 0) return attention_fused(q, k, v, heads, scale);
#endif
    return attention_reference(q, k, v, heads, scale, upcast_softmax);
  }
  const bool tiny = q.size(1) * k.size(1) < kTiledMinScores;
  if (recording || tiny) return attention_reference(q, k, v, heads, scale, upcast_softmax);
  return attention_tiled(q, k, v, heads, scale, attention_tiling());
}

void set_attention_tiling(AttentionTiling tiling) {
  g_query_block = tiling.query_block;
  g_key_block = tiling.key_block;
  g_stock_softmax = tiling.stock_softmax;
}

std::int64_t own_softmax_rows() { return g_own_softmax_rows.load(std::memory_order_relaxed); }

AttentionTiling attention_tiling() { return {g_query_block.load(), g_key_block.load(), g_stock_softmax.load()}; }

AttentionImpl::AttentionImpl(const AttentionOptions& o) : opt_(o) {
  if (opt_.dim_head <= 0) opt_.dim_head = opt_.query_dim / std::max<std::int64_t>(1, opt_.heads);
  const auto inner = opt_.heads * opt_.dim_head;
  const auto kv_dim = opt_.cross_attention_dim > 0 ? opt_.cross_attention_dim : opt_.query_dim;
  if (opt_.group_norm_groups > 0)
    group_norm_ = register_module("group_norm", GroupNorm(opt_.group_norm_groups, opt_.query_dim,
                                                          opt_.group_norm_eps, opt_.alloc));
  to_q_ = register_module("to_q", Linear(opt_.query_dim, inner, opt_.qkv_bias, opt_.alloc));
  to_k_ = register_module("to_k", Linear(kv_dim, inner, opt_.qkv_bias, opt_.alloc));
  to_v_ = register_module("to_v", Linear(kv_dim, inner, opt_.qkv_bias, opt_.alloc));
  to_out_0_ = Linear(inner, opt_.query_dim, /*bias=*/true, opt_.alloc);
  to_out_ = register_module("to_out", torch::nn::ModuleList());
  to_out_->push_back(to_out_0_);  // diffusers' to_out = [Linear, Dropout]: key "to_out.0"
}

torch::Tensor AttentionImpl::forward(const torch::Tensor& input, const torch::Tensor& context) {
  torch::Tensor x = input;
  std::int64_t B = 0, C = 0, H = 0, W = 0;
  const bool spatial = input.dim() == 4;
  if (spatial) {
    B = input.size(0), C = input.size(1), H = input.size(2), W = input.size(3);
    x = input.view({B, C, H * W}).transpose(1, 2);
  }
  if (group_norm_) x = group_norm_->forward(x.transpose(1, 2)).transpose(1, 2);
  const torch::Tensor& kv = context.defined() ? context : x;
  auto q = to_q_->forward(x);
  auto k = to_k_->forward(kv);
  auto v = to_v_->forward(kv);
  auto h = attention(q, k, v, opt_.heads, 1.0 / std::sqrt(double(opt_.dim_head)), opt_.upcast_softmax);
  h = to_out_0_->forward(h);
  if (spatial) h = h.transpose(1, 2).reshape({B, C, H, W});
  if (opt_.residual_connection) h = h + input;
  return h;
}

}  // namespace texture::diffusion
