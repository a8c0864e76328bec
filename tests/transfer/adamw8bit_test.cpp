// The 8-bit optimizer states (nn/training/blockwise8.h, adamw8bit.h): the dynamic maps and the
// block-wise quantization against bitsandbytes (tests/fixtures/optim8bit, made by
// scripts/fixtures/blockwise8_fixtures.py), the update against torch's AdamW, and save / load.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <torch/optim/adamw.h>

#include "core/error.h"
#include "io/safetensors.h"
#include "nn/training/adamw8bit.h"
#include "nn/training/blockwise8.h"
#include "support/test_support.h"

namespace texture::training {
namespace {
namespace fs = std::filesystem;

std::shared_ptr<SafetensorsFile> fixture() {
  return SafetensorsFile::open(
      (test::source_dir() / "tests" / "fixtures" / "optim8bit" / "blockwise8_case.safetensors").string());
}

TEST(Blockwise8, DynamicMapsAreBitsandbytesBitForBit) {
  const auto f = fixture();
  for (const bool is_signed : {true, false}) {
    const auto expected = f->get(is_signed ? "map_signed" : "map_unsigned").to_f32();
    const auto& map = dynamic_map(is_signed);
    ASSERT_EQ(expected.size(), map.size());
    for (std::size_t i = 0; i < map.size(); ++i)
      EXPECT_EQ(map[i], expected[i]) << (is_signed ? "signed " : "unsigned ") << i;
  }
}

// bitsandbytes 0.50.2 on the CPU rounds through a 65536-bin table over [-1, 1], which is the
// nearest code only for |x / absmax| above ~0.05 (0.08 unsigned; fixture README). Ours is the nearest code
// everywhere: the same code there, and never a larger error anywhere.
TEST(Blockwise8, QuantizationMatchesBitsandbytesAndIsNeverLessAccurate) {
  const auto f = fixture();
  for (const bool is_signed : {true, false}) {
    const std::string suffix = is_signed ? "_signed" : "_unsigned";
    const auto x = f->get("x" + suffix).to_f32();
    const auto ref_absmax = f->get("absmax" + suffix).to_f32();
    const TensorView& ref_codes_view = f->get("codes" + suffix);
    const std::uint8_t* ref_codes = ref_codes_view.data;
    const auto& map = dynamic_map(is_signed);
    const auto n = static_cast<std::int64_t>(x.size());
    ASSERT_EQ(static_cast<std::int64_t>(ref_absmax.size()), (n + kQuantBlock - 1) / kQuantBlock);
    int same_where_exact = 0, zero_blocks = 0;
    for (std::int64_t b = 0; b * kQuantBlock < n; ++b) {
      const std::int64_t o = b * kQuantBlock, len = std::min(kQuantBlock, n - o);
      std::vector<std::uint8_t> codes(static_cast<std::size_t>(len));
      float absmax = -1;
      quantize_block(x.data() + o, len, is_signed, codes.data(), &absmax);
      ASSERT_EQ(absmax, ref_absmax[static_cast<std::size_t>(b)]) << suffix << " block " << b;
      std::vector<float> back(static_cast<std::size_t>(len));
      dequantize_block(codes.data(), len, is_signed, absmax, back.data());
      if (absmax == 0) {
        ++zero_blocks;
        for (float v : back) EXPECT_EQ(v, 0.0f);
        continue;
      }
      for (std::int64_t i = 0; i < len; ++i) {
        const float y = x[static_cast<std::size_t>(o + i)] * (1.0f / absmax);
        const std::uint8_t ours = codes[static_cast<std::size_t>(i)], theirs = ref_codes[o + i];
        EXPECT_LE(std::fabs(y - map[ours]), std::fabs(y - map[theirs])) << suffix << " element " << o + i;
        if (std::fabs(y) >= (is_signed ? 0.05f : 0.1f)) {
          EXPECT_EQ(ours, theirs) << suffix << " element " << o + i << " y " << y;
          ++same_where_exact;
        }
        if (!is_signed && y > 0) EXPECT_NE(map[ours], 0.0f) << "a positive second moment became 0 at " << o + i;
        if (y == 0) EXPECT_EQ(map[ours], 0.0f);
      }
    }
    EXPECT_EQ(zero_blocks, 1) << suffix;        // the fixture's all-zero block
    EXPECT_GT(same_where_exact, 50) << suffix;  // the comparison ran on many elements
  }
}

std::vector<at::Tensor> make_params(std::vector<std::int64_t> sizes, std::uint64_t seed) {
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  std::vector<at::Tensor> out;
  for (auto n : sizes) out.push_back(at::randn({n}, gen, at::TensorOptions().dtype(at::kFloat)).requires_grad_(true));
  return out;
}
std::vector<at::Tensor> clones(const std::vector<at::Tensor>& ps) {
  std::vector<at::Tensor> out;
  for (const auto& p : ps) out.push_back(p.detach().clone().requires_grad_(true));
  return out;
}
// Gradients of step k: normal, a different scale per parameter and step; with `mixed`, a
// quarter of the elements 1e-4 times smaller than the rest (the dynamic range the map is for).
void set_grads(std::vector<at::Tensor>& ps, int k, bool mixed = false) {
  auto gen = at::make_generator<at::CPUGeneratorImpl>(1000 + static_cast<std::uint64_t>(k));
  for (std::size_t i = 0; i < ps.size(); ++i) {
    auto g = at::randn(ps[i].sizes(), gen, at::TensorOptions().dtype(at::kFloat)) * (0.1 + 0.05 * double(i + k % 3));
    if (mixed) g.narrow(0, 0, ps[i].numel() / 4).mul_(1e-4);
    ps[i].mutable_grad() = g;
  }
}

// The definition of the 8-bit optimizer, written out with tensor ops: torch's AdamW update on
// float32 moments, which after every step are replaced by their block-wise 8-bit values.
struct QuantizedReference {
  std::vector<at::Tensor> params, m, v;
  std::int64_t step = 0;
  void update(const BlockwiseAdamWOptions& o) {
    ++step;
    const double bc1 = 1 - std::pow(o.beta1, double(step)), bc2 = 1 - std::pow(o.beta2, double(step));
    at::NoGradGuard no_grad;
    for (std::size_t i = 0; i < params.size(); ++i) {
      const at::Tensor& g = params[i].grad();
      params[i].mul_(1 - o.lr * o.weight_decay);
      m[i].mul_(o.beta1).add_(g, 1 - o.beta1);
      v[i].mul_(o.beta2).addcmul_(g, g, 1 - o.beta2);
      params[i].addcdiv_(m[i], v[i].sqrt() / std::sqrt(bc2) + o.eps, -o.lr / bc1);
      if (params[i].numel() < o.min_8bit_size) continue;
      for (const bool is_signed : {true, false}) {
        at::Tensor& t = is_signed ? m[i] : v[i];
        float* x = t.data_ptr<float>();
        const std::int64_t n = t.numel();
        for (std::int64_t b = 0; b * kQuantBlock < n; ++b) {
          const std::int64_t off = b * kQuantBlock, len = std::min(kQuantBlock, n - off);
          std::vector<std::uint8_t> codes(static_cast<std::size_t>(len));
          float absmax = 0;
          quantize_block(x + off, len, is_signed, codes.data(), &absmax);
          dequantize_block(codes.data(), len, is_signed, absmax, x + off);
        }
      }
    }
  }
};

const BlockwiseAdamWOptions kOptions{1e-2, 0.9, 0.999, 1e-8, 1e-2, 4096};

TEST(AdamW8bit, Float32StatesAreTorchAdamW) {
  auto ours = make_params({3000, 5000, 100}, 1), theirs = clones(ours);
  BlockwiseAdamWOptions o = kOptions;
  o.min_8bit_size = std::numeric_limits<std::int64_t>::max();  // every state float32
  BlockwiseAdamW opt(ours, o);
  torch::optim::AdamW ref(theirs, torch::optim::AdamWOptions(o.lr).weight_decay(o.weight_decay));
  for (int k = 0; k < 20; ++k) {
    set_grads(ours, k);
    set_grads(theirs, k);
    opt.step();
    ref.step();
  }
  for (std::size_t i = 0; i < ours.size(); ++i) {
    EXPECT_FALSE(opt.is_8bit(i));
    EXPECT_TRUE(at::allclose(ours[i], theirs[i], 1e-5, 1e-6))
        << i << ": " << (ours[i] - theirs[i]).abs().max().item<float>();
    EXPECT_GT((ours[i] - make_params({3000, 5000, 100}, 1)[i]).abs().max().item<float>(), 1e-2);  // it moved
  }
}

TEST(AdamW8bit, EightBitStatesTrackFloat32AdamWInAQuarterOfTheMemory) {
  const std::vector<std::int64_t> sizes{3 * kQuantBlock + 517, 20000, 100};
  const auto start = make_params(sizes, 2);
  auto ours = clones(start), theirs = clones(start);
  BlockwiseAdamW opt(ours, kOptions);
  torch::optim::AdamW ref(theirs, torch::optim::AdamWOptions(kOptions.lr).weight_decay(kOptions.weight_decay));
  for (int k = 0; k < 50; ++k) {
    set_grads(ours, k);
    set_grads(theirs, k);
    opt.step();
    ref.step();
  }
  EXPECT_TRUE(opt.is_8bit(0) && opt.is_8bit(1));
  EXPECT_FALSE(opt.is_8bit(2));  // below min_8bit_size: float32, as bitsandbytes
  const std::int64_t big = sizes[0] + sizes[1];
  const std::int64_t blocks = (sizes[0] + kQuantBlock - 1) / kQuantBlock + (sizes[1] + kQuantBlock - 1) / kQuantBlock;
  EXPECT_EQ(opt.state_bytes(), 2 * big + 8 * blocks + 8 * sizes[2]);
  for (std::size_t i = 0; i < 2; ++i) {
    const double moved = (theirs[i] - start[i]).norm().item<double>();
    const double error = (ours[i] - theirs[i]).norm().item<double>();
    EXPECT_GT(moved, 1.0);
    EXPECT_LT(error, 0.03 * moved) << "parameter " << i << ": error " << error << " of a movement " << moved;
    EXPECT_GT(error, 0.0);  // the states really are rounded
  }
  EXPECT_TRUE(at::allclose(ours[2], theirs[2], 1e-5, 1e-6));
}

// Several blocks, a partial last block, blocks run in parallel, widely mixed magnitudes.
TEST(AdamW8bit, IsAdamWOnMomentsStoredBlockwise8bit) {
  const std::vector<std::int64_t> sizes{3 * kQuantBlock + 517, 20000, 100};
  const auto start = make_params(sizes, 6);
  auto ours = clones(start);
  QuantizedReference ref{clones(start), {}, {}};
  for (auto n : sizes) ref.m.push_back(at::zeros({n})), ref.v.push_back(at::zeros({n}));
  BlockwiseAdamW opt(ours, kOptions);
  for (int k = 0; k < 30; ++k) {
    set_grads(ours, k, true);
    set_grads(ref.params, k, true);
    opt.step();
    ref.update(kOptions);
  }
  // Float32 rounding differs between the fused loop and the tensor ops, and a value on the edge
  // between two codes may then round the other way: a few elements end a fraction of one
  // step (lr) apart; the rest agree to float32 precision.
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    const at::Tensor diff = (ours[i] - ref.params[i]).abs();
    EXPECT_LT(diff.max().item<float>(), 0.1 * kOptions.lr) << i;
    EXPECT_LT((diff > 1e-5).sum().item<std::int64_t>(), sizes[i] / 100) << i;
  }
}

TEST(AdamW8bit, SaveAndLoadContinueExactly) {
  const std::vector<std::int64_t> sizes{kQuantBlock + 5, 300};
  auto whole = make_params(sizes, 3);
  auto split = clones(whole);
  BlockwiseAdamW a(whole, kOptions);
  for (int k = 0; k < 8; ++k) set_grads(whole, k), a.step();

  const auto dir = test::temp_dir("adamw8bit_resume");
  {
    BlockwiseAdamW b(split, kOptions);
    for (int k = 0; k < 4; ++k) set_grads(split, k), b.step();
    b.save((dir / "state.safetensors").string());
  }
  auto resumed = clones(split);
  BlockwiseAdamW c(resumed, kOptions);
  c.load((dir / "state.safetensors").string());
  for (int k = 4; k < 8; ++k) set_grads(resumed, k), c.step();
  for (std::size_t i = 0; i < sizes.size(); ++i) EXPECT_TRUE(at::equal(whole[i], resumed[i])) << i;

  auto other = make_params({kQuantBlock + 5}, 4);
  BlockwiseAdamW d(other, kOptions);
  EXPECT_THROW(d.load((dir / "state.safetensors").string()), Error);  // another parameter list
  EXPECT_THROW(d.load((dir / "missing.safetensors").string()), Error);
}

TEST(AdamW8bit, ParameterWithoutGradientIsSkipped) {
  auto ps = make_params({5000, 5000}, 5);
  const at::Tensor before = ps[1].detach().clone();
  BlockwiseAdamW opt(ps, kOptions);
  set_grads(ps, 0);
  ps[1].mutable_grad().reset();
  opt.step();
  EXPECT_TRUE(at::equal(ps[1], before));
  EXPECT_FALSE(at::equal(ps[0], make_params({5000, 5000}, 5)[0]));
}

}  // namespace
}  // namespace texture::training
