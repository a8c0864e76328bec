#include "diffusion/attention.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <torch/nn/modules/container/modulelist.h>
#include <torch/utils.h>

#include "core/error.h"

namespace texture::diffusion {
namespace {

std::atomic<std::int64_t> g_query_block{0};
std::atomic<std::int64_t> g_key_block{0};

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

  // The scale goes into q once (in float32, then rounded to the compute dtype once), so the
  // tiles need no extra pass over the scores.
  auto qs = dtype == at::kFloat || dtype == at::kDouble ? q * scale : (q.to(at::kFloat) * scale).to(dtype);
  // Per-head contiguous operands so every product below is a plain 2-D GEMM (oneDNN for bf16).
  auto qh = qs.view({B, Nq, heads, D}).permute({0, 2, 1, 3}).contiguous();  // [B, H, Nq, D]
  auto kt = k.reshape({B, Nk, heads, D}).permute({0, 2, 3, 1}).contiguous();  // [B, H, D, Nk]
  auto vh = v.reshape({B, Nk, heads, D}).permute({0, 2, 1, 3}).contiguous();  // [B, H, Nk, D]
  auto out = at::empty({B, Nq, heads, D}, q.options());

  const std::int64_t q_tiles = (Nq + qb - 1) / qb;
  const std::int64_t tasks = B * heads * q_tiles;
  // One tile per task; the ATen ops inside run single-threaded (nested parallel regions are
  // serial), so the two cores work on independent tiles with no synchronisation per op.
  at::parallel_for(0, tasks, 1, [&](std::int64_t begin, std::int64_t end) {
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
        auto p = at::softmax(at::mm(q_tile, k_head), -1);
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

torch::Tensor attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                        std::int64_t heads, double scale, bool upcast_softmax) {
  const bool recording = at::GradMode::is_enabled() && (q.requires_grad() || k.requires_grad() || v.requires_grad());
  FlopCounter::add(4.0 * double(q.size(0)) * double(q.size(1)) * double(k.size(1)) * double(q.size(2)));
  const bool tiny = q.size(1) * k.size(1) < kTiledMinScores;
  if (recording || tiny) return attention_reference(q, k, v, heads, scale, upcast_softmax);
  return attention_tiled(q, k, v, heads, scale, attention_tiling());
}

void set_attention_tiling(AttentionTiling tiling) {
  g_query_block = tiling.query_block;
  g_key_block = tiling.key_block;
}

AttentionTiling attention_tiling() { return {g_query_block.load(), g_key_block.load()}; }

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
