// Multi-head scaled dot-product attention, and diffusers' `Attention` module (to_q, to_k,
// to_v, to_out.0, optionally its own group_norm and residual, as the VAE uses it).
//
// Speed is the point of this file: libtorch 1.13 has no fused attention, and at a 64x64 latent
// the UNet's self-attention has 4096 tokens, whose full score matrix (heads x 4096 x 4096) is
// 335 MB per batch row in float32. attention_tiled() never builds it: it walks query blocks
// (in parallel) and key blocks with a running max and sum (the online softmax of
// flash-attention), doing the two products with 2-D matrix products so that bfloat16 goes
// through oneDNN with float32 accumulation. attention_reference() is the literal diffusers
// computation (scores * scale, softmax, @ v) for parity checks and tiny shapes.
#pragma once

#include <cstdint>

#include <torch/nn/module.h>
#include <torch/nn/modules/container/modulelist.h>

#include "nn/diffusion/layers.h"

namespace texture::diffusion {

struct AttentionTiling {
  std::int64_t query_block = 0;  // queries per tile; 0 = automatic (measured defaults)
  std::int64_t key_block = 0;    // keys per inner step; 0 = automatic; >= Nk = one pass
  // bf16 one-pass tiles: at::softmax instead of the vectorised row softmax of attention.cpp
  // (for the tests and the bench that compare the two).
  bool stock_softmax = false;
};

// q [B, Nq, H*D], k / v [B, Nk, H*D] -> [B, Nq, H*D]; softmax(scale * q k^T) v per head.
// `upcast_softmax` (reference path): scores and softmax in float32 even for bf16/fp16 inputs.
// The tiled path ignores it: its GEMMs accumulate in float32 (oneDNN) but return scores in the
// input dtype, and the softmax accumulates in float32 internally; for float32 inputs the two
// paths agree to rounding (tests/diffusion/attention_test.cpp).
torch::Tensor attention_reference(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                                  std::int64_t heads, double scale, bool upcast_softmax);
torch::Tensor attention_tiled(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                              std::int64_t heads, double scale, AttentionTiling tiling = {});
// The one networks call: on the CPU the tiled path for large inference shapes, the reference
// path when autograd is recording (training) or the problem is tiny (where tiling buys
// nothing); on CUDA libtorch's fused scaled_dot_product_attention (libtorch >= 2.1,
// nn/diffusion/torch_compat.h), else the reference path.
torch::Tensor attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                        std::int64_t heads, double scale, bool upcast_softmax);

// How many score rows the vectorised bf16 row softmax has processed in this process (tests
// tell it apart from at::softmax with it: the two round identically on most inputs).
std::int64_t own_softmax_rows();

// Process-wide tiling override for benchmarks (0 fields = automatic).
void set_attention_tiling(AttentionTiling tiling);
AttentionTiling attention_tiling();

struct AttentionOptions {
  std::int64_t query_dim = 0;
  std::int64_t cross_attention_dim = 0;  // 0: self-attention (k/v from the query stream)
  std::int64_t heads = 1;
  std::int64_t dim_head = 0;
  bool qkv_bias = false;
  bool upcast_softmax = false;
  std::int64_t group_norm_groups = 0;  // >0: group_norm on the 4-D input, as in the VAE
  double group_norm_eps = 1e-6;
  bool residual_connection = false;
  LayerAlloc alloc;
};

// diffusers.models.attention_processor.Attention with the classic AttnProcessor. forward()
// takes tokens [B, N, C] or, with a group_norm, feature maps [B, C, H, W] (returned as such).
class AttentionImpl : public torch::nn::Module {
 public:
  explicit AttentionImpl(const AttentionOptions& o);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& context = {});

 private:
  AttentionOptions opt_;
  GroupNorm group_norm_{nullptr};
  Linear to_q_{nullptr}, to_k_{nullptr}, to_v_{nullptr}, to_out_0_{nullptr};
  torch::nn::ModuleList to_out_{nullptr};
};
TORCH_MODULE(Attention);

}  // namespace texture::diffusion
