// The layers' inference fast paths (conv as im2col + GEMM at small maps, Linear as GEMM + an
// in-place bias, float32 norms for bf16, fused GroupNorm + SiLU) against the stock ATen ops
// they replace, and the autograd path (the one training takes) against the same ops.
#include <gtest/gtest.h>

#include <ATen/ATen.h>
#include <torch/utils.h>

#include "nn/diffusion/layers.h"
#include "nn/diffusion/runtime.h"

namespace texture::diffusion {
namespace {

double max_diff(const at::Tensor& a, const at::Tensor& b) {
  return (a.to(at::kDouble) - b.to(at::kDouble)).abs().max().item<double>();
}

Conv2d random_conv(std::int64_t in, std::int64_t out, std::int64_t k, std::int64_t stride, std::int64_t pad, bool bias,
                   c10::ScalarType dtype = at::kFloat) {
  Conv2d c(in, out, k, stride, pad, bias, LayerAlloc{dtype});
  init_random_weights(*c, 7);
  return c;
}

struct ConvCase {
  std::int64_t in, out, k, stride, pad, batch, size;
  bool bias;
};

TEST(Layers, ConvInferenceMatchesConv2dOnSmallAndLargeMaps) {
  init_torch_runtime();
  at::manual_seed(1);
  // 3x3 / 1x1, stride 1 and 2 (the UNet's downsamplers), odd sizes, with and without bias;
  // 8x8 and 5x7 maps take the GEMM path, 24x24 at batch 2 (1152 positions) the stock one.
  const ConvCase cases[] = {{16, 24, 3, 1, 1, 2, 8, true},  {24, 16, 3, 2, 1, 2, 9, true}, {16, 8, 1, 1, 0, 2, 8, true},
                            {8, 16, 3, 1, 1, 1, 7, false},  {8, 8, 3, 2, 0, 1, 8, true},  {16, 16, 3, 1, 1, 2, 24, true}};
  for (const auto& c : cases) {
    auto conv = random_conv(c.in, c.out, c.k, c.stride, c.pad, c.bias);
    auto x = at::randn({c.batch, c.in, c.size, c.size == 7 ? 5 : c.size});
    torch::NoGradGuard no_grad;
    const auto ref = at::conv2d(x.to(at::kDouble), conv->weight.to(at::kDouble),
                                c.bias ? conv->bias.to(at::kDouble) : at::Tensor(), {c.stride, c.stride}, {c.pad, c.pad});
    const auto gemm_before = fast_path_counts().gemm_conv;
    const auto y = conv->forward(x);
    ASSERT_EQ(y.sizes(), ref.sizes());
    EXPECT_LE(max_diff(y, ref), 1e-5) << c.in << "->" << c.out << " k" << c.k << " s" << c.stride << " @" << c.size;
    const bool small = c.batch * y.size(2) * y.size(3) <= 512;  // layers.cpp kGemmConvMaxPositions
    EXPECT_EQ(fast_path_counts().gemm_conv - gemm_before, small ? 1 : 0) << "path taken @" << c.size;
  }
}

TEST(Layers, ConvIsDifferentiableAndAgreesWithInference) {
  init_torch_runtime();
  at::manual_seed(2);
  auto conv = random_conv(16, 8, 3, 1, 1, true);
  auto x = at::randn({2, 16, 8, 8}).requires_grad_(true);
  const auto gemm_before = fast_path_counts().gemm_conv;
  auto y = conv->forward(x);  // grad mode: the stock op
  EXPECT_EQ(fast_path_counts().gemm_conv, gemm_before);
  y.square().sum().backward();
  ASSERT_TRUE(x.grad().defined());
  ASSERT_TRUE(conv->weight.grad().defined());
  EXPECT_GT(conv->weight.grad().abs().sum().item<double>(), 0);
  torch::NoGradGuard no_grad;
  EXPECT_LE(max_diff(y.detach(), conv->forward(x.detach())), 1e-5);
  EXPECT_EQ(fast_path_counts().gemm_conv - gemm_before, 1);  // no grad: the GEMM path (8x8, batch 2)
}

TEST(Layers, LinearInferenceMatchesLinear) {
  init_torch_runtime();
  at::manual_seed(3);
  torch::NoGradGuard no_grad;
  Linear lin(48, 40, true, LayerAlloc{});
  init_random_weights(*lin, 3);
  auto x = at::randn({2, 77, 48});
  const auto ref = at::linear(x.to(at::kDouble), lin->weight.to(at::kDouble), lin->bias.to(at::kDouble));
  const auto linear_before = fast_path_counts().inplace_bias_linear;
  const auto y = lin->forward(x);
  EXPECT_EQ(fast_path_counts().inplace_bias_linear - linear_before, 1);
  ASSERT_EQ(y.sizes(), ref.sizes());
  EXPECT_LE(max_diff(y, ref), 1e-5);
  // bf16: within bf16 rounding of the float64 result (outputs are O(1)).
  Linear lb(48, 40, true, LayerAlloc{at::kBFloat16});
  lb->weight.copy_(lin->weight);
  lb->bias.copy_(lin->bias);
  const auto yb = lb->forward(x.to(at::kBFloat16));
  EXPECT_EQ(yb.scalar_type(), at::kBFloat16);
  EXPECT_LE(max_diff(yb, ref), 0.03);
}

TEST(Layers, Bf16NormsAreCloserToFloat32ThanTheStockBf16Kernels) {
  init_torch_runtime();
  at::manual_seed(4);
  torch::NoGradGuard no_grad;
  GroupNorm gn(4, 32, 1e-5, LayerAlloc{at::kBFloat16});
  gn->weight.copy_(at::rand({32}) + 0.5);
  gn->bias.copy_(at::randn({32}));
  auto x = (at::randn({2, 32, 9, 9}) * 3 + 1).to(at::kBFloat16);
  const auto w = gn->weight.to(at::kDouble), b = gn->bias.to(at::kDouble);
  const auto ref = at::group_norm(x.to(at::kDouble), 4, w, b, 1e-5);
  const auto stock = at::group_norm(x, 4, gn->weight, gn->bias, 1e-5);
  const auto norms_before = fast_path_counts().float32_norm;
  const auto y = gn->forward(x);
  EXPECT_EQ(fast_path_counts().float32_norm - norms_before, 1);
  EXPECT_EQ(y.scalar_type(), at::kBFloat16);
  // One bf16 rounding of the float result: half an ulp of |y| <= ~8.
  EXPECT_LE(max_diff(y, ref), 0.02);
  EXPECT_LE(max_diff(y, ref), max_diff(stock, ref) + 1e-9);
  const auto ys = gn->forward_silu(x);
  EXPECT_LE(max_diff(ys, at::silu(ref)), 0.02);

  LayerNorm ln(32, 1e-5, LayerAlloc{at::kBFloat16});
  ln->weight.copy_(gn->weight);
  ln->bias.copy_(gn->bias);
  auto t = (at::randn({2, 50, 32}) * 3 + 1).to(at::kBFloat16);
  const auto lref = at::layer_norm(t.to(at::kDouble), {32}, w, b, 1e-5);
  const auto ly = ln->forward(t);
  EXPECT_EQ(ly.scalar_type(), at::kBFloat16);
  EXPECT_LE(max_diff(ly, lref), 0.02);
}

TEST(Layers, GroupNormSiluIsDifferentiable) {
  init_torch_runtime();
  at::manual_seed(5);
  GroupNorm gn(2, 8, 1e-5, LayerAlloc{});
  {
    torch::NoGradGuard no_grad;
    gn->weight.fill_(1.0);
    gn->bias.zero_();
  }
  auto x = at::randn({1, 8, 4, 4}).requires_grad_(true);
  const auto norms_before = fast_path_counts().float32_norm;
  auto y = gn->forward_silu(x);
  EXPECT_EQ(fast_path_counts().float32_norm, norms_before);  // autograd: the stock ops
  const auto ref = at::silu(at::group_norm(x, 2, gn->weight, gn->bias, 1e-5));
  EXPECT_LE(max_diff(y.detach(), ref.detach()), 1e-6);
  y.sum().backward();
  ASSERT_TRUE(x.grad().defined());
  EXPECT_GT(x.grad().abs().sum().item<double>(), 0);
}

}  // namespace
}  // namespace texture::diffusion
