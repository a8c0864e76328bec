// The tiled (online-softmax) attention against the literal reference computation and against
// float64, for single-pass and key-blocked tilings, ragged tiles, cross-attention and bf16.
#include <gtest/gtest.h>

#include <ATen/ATen.h>
#include <torch/utils.h>

#include "core/error.h"
#include "nn/diffusion/attention.h"
#include "nn/diffusion/runtime.h"
#include "support/test_support.h"

namespace texture::diffusion {
namespace {

struct Shape {
  std::int64_t B, Nq, Nk, heads, D;
};

double max_diff(const at::Tensor& a, const at::Tensor& b) {
  return (a.to(at::kDouble) - b.to(at::kDouble)).abs().max().item<double>();
}

TEST(Attention, TiledMatchesTheReferenceInFloat32) {
  init_torch_runtime();
  torch::NoGradGuard no_grad;
  at::manual_seed(1);
  const Shape shapes[] = {{2, 300, 300, 5, 16}, {1, 1024, 77, 2, 32}, {2, 257, 511, 1, 64}};
  const AttentionTiling tilings[] = {{64, 100000}, {100, 128}, {256, 77}, {37, 50}};
  for (const auto& s : shapes) {
    auto q = at::randn({s.B, s.Nq, s.heads * s.D}) * 2, k = at::randn({s.B, s.Nk, s.heads * s.D}) * 2,
         v = at::randn({s.B, s.Nk, s.heads * s.D});
    const double scale = 1.0 / std::sqrt(double(s.D));
    const auto exact = attention_reference(q.to(at::kDouble), k.to(at::kDouble), v.to(at::kDouble), s.heads, scale, false);
    const auto ref32 = attention_reference(q, k, v, s.heads, scale, false);
    EXPECT_LE(max_diff(ref32, exact), 1e-5);
    for (const auto& t : tilings) {
      const auto tiled = attention_tiled(q, k, v, s.heads, scale, t);
      ASSERT_EQ(tiled.sizes(), ref32.sizes());
      EXPECT_LE(max_diff(tiled, exact), 2e-5) << "Nq " << s.Nq << " Nk " << s.Nk << " tile " << t.query_block << "x"
                                              << t.key_block;
    }
  }
}

TEST(Attention, Bfloat16TiledIsWithinBfloat16Rounding) {
  init_torch_runtime();
  torch::NoGradGuard no_grad;
  at::manual_seed(2);
  const Shape s{2, 1024, 1024, 5, 64};
  auto q = at::randn({s.B, s.Nq, s.heads * s.D}), k = at::randn({s.B, s.Nk, s.heads * s.D}),
       v = at::randn({s.B, s.Nk, s.heads * s.D});
  const double scale = 0.125;
  const auto exact = attention_reference(q.to(at::kDouble), k.to(at::kDouble), v.to(at::kDouble), s.heads, scale, false);
  const auto qb = q.to(at::kBFloat16), kb = k.to(at::kBFloat16), vb = v.to(at::kBFloat16);
  const auto ref_bf16 = attention_reference(qb, kb, vb, s.heads, scale, false);
  const double ref_err = max_diff(ref_bf16, exact);
  for (const AttentionTiling t : {AttentionTiling{256, 4096}, AttentionTiling{128, 256}}) {
    const auto tiled = attention_tiled(qb, kb, vb, s.heads, scale, t);
    EXPECT_EQ(tiled.scalar_type(), at::kBFloat16);
    const double err = max_diff(tiled, exact);
    // No worse than diffusers' own bf16 computation (scores and softmax in bf16).
    EXPECT_LE(err, std::max(ref_err, 0.02) * test::bf16_error_scale())
        << t.query_block << "x" << t.key_block << " reference bf16 " << ref_err;
  }
}

TEST(Attention, OwnBf16SoftmaxMatchesTheStockOne) {
  init_torch_runtime();
  torch::NoGradGuard no_grad;
  at::manual_seed(4);
  // Key counts that are not a multiple of the kernel's 16 lanes, and large score ranges.
  for (const Shape s : {Shape{2, 300, 1000, 2, 32}, Shape{1, 257, 77, 1, 64}}) {
    auto q = (at::randn({s.B, s.Nq, s.heads * s.D}) * 3).to(at::kBFloat16);
    auto k = (at::randn({s.B, s.Nk, s.heads * s.D}) * 3).to(at::kBFloat16);
    auto v = at::randn({s.B, s.Nk, s.heads * s.D}).to(at::kBFloat16);
    const double scale = 1.0 / std::sqrt(double(s.D));
    const auto exact = attention_reference(q.to(at::kDouble), k.to(at::kDouble), v.to(at::kDouble), s.heads, scale, false);
    // One pass over all keys (key block >= Nk): the path where the row softmax applies.
    AttentionTiling own{128, 100000, false}, stock{128, 100000, true};
    const auto rows_before = own_softmax_rows();
    const auto a = attention_tiled(q, k, v, s.heads, scale, own);
    const auto rows_own = own_softmax_rows();
    const auto b = attention_tiled(q, k, v, s.heads, scale, stock);
    // The own kernel took every score row of the first call and none of the second.
    EXPECT_EQ(rows_own - rows_before, s.B * s.heads * s.Nq);
    EXPECT_EQ(own_softmax_rows(), rows_own);
    const double err_own = max_diff(a, exact), err_stock = max_diff(b, exact);
    EXPECT_LE(err_own, std::max(1.5 * err_stock, 0.02)) << "stock " << err_stock;
    EXPECT_LE(max_diff(a, b), 0.03);
  }
}

TEST(Attention, DispatcherUsesTheDifferentiablePathWhenRecording) {
  init_torch_runtime();
  at::manual_seed(3);
  auto q = at::randn({1, 600, 32}).requires_grad_(true);
  auto k = at::randn({1, 600, 32}), v = at::randn({1, 600, 32});
  auto out = attention(q, k, v, 2, 0.25, false);
  out.sum().backward();
  ASSERT_TRUE(q.grad().defined());
  EXPECT_GT(q.grad().abs().sum().item<double>(), 0);
  // Same values as the tiled path without autograd.
  torch::NoGradGuard no_grad;
  EXPECT_LE(max_diff(out.detach(), attention_tiled(q.detach(), k, v, 2, 0.25)), 1e-5);
}

TEST(Attention, BadShapesAreErrors) {
  EXPECT_THROW(attention_tiled(at::zeros({1, 4, 6}), at::zeros({1, 4, 6}), at::zeros({1, 4, 6}), 4, 1.0), Error);
  EXPECT_THROW(attention_tiled(at::zeros({1, 4, 8}), at::zeros({1, 5, 8}), at::zeros({1, 4, 8}), 2, 1.0), Error);
  EXPECT_THROW(attention_reference(at::zeros({4, 8}), at::zeros({4, 8}), at::zeros({4, 8}), 2, 1.0, false), Error);
}

}  // namespace
}  // namespace texture::diffusion
