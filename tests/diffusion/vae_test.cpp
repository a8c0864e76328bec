// AutoencoderKL against every vae/ reference case (float32 within each output's stated
// tolerance; bf16 within the measured tolerance), and the legacy attention names.
#include <gtest/gtest.h>

#include <filesystem>

#include <ATen/ATen.h>
#include <torch/utils.h>

#include "core/error.h"
#include "nn/tools/case_file.h"
#include "nn/diffusion/runtime.h"
#include "nn/diffusion/vae.h"
#include "nn/diffusion/weights.h"
#include "io/safetensors.h"
#include "support/test_support.h"

namespace texture::diffusion {
namespace {
namespace fs = std::filesystem;

// bf16 vs the float32 reference, relative to each output's largest magnitude; measured
// 5.6e-3 to 2.5e-2 on these cases (docs/PERFORMANCE.md); the bound leaves 2x headroom.
constexpr double kBf16RelativeTolerance = 5e-2;

fs::path vae_dir() { return test::reference_dir() / "vae"; }

std::map<std::string, at::Tensor> encode_outputs(AutoencoderKL& vae, const CaseFile& cs, c10::ScalarType dtype) {
  torch::NoGradGuard no_grad;
  auto p = vae->encode(cs.tensor("image").to(dtype));
  auto sample = p.sample(cs.tensor("noise").to(dtype));
  return {{"moments", p.moments}, {"mean", p.mean},   {"logvar", p.logvar},
          {"std", p.std},         {"sample", sample}, {"sample_scaled", sample * vae->scaling_factor()}};
}

void expect_encode_case(AutoencoderKL& vae, const std::string& name, c10::ScalarType dtype) {
  CaseFile cs((vae_dir() / (name + ".safetensors")).string());
  const auto outs = encode_outputs(vae, cs, dtype);
  for (const auto& [key, out] : outs) {
    const auto expected = cs.tensor(key);
    const double err = max_abs_diff(out.to(at::kFloat), expected);
    if (dtype == at::kFloat) {
      const double atol = cs.atol(key);
      ASSERT_GT(atol, 0) << key;
      EXPECT_LE(err, atol) << name << " " << key;
    } else {
      EXPECT_LE(err, kBf16RelativeTolerance * test::bf16_error_scale() * expected.abs().max().item<double>())
          << name << " " << key;
    }
  }
}

void expect_decode_case(AutoencoderKL& vae, const std::string& name, c10::ScalarType dtype) {
  CaseFile cs((vae_dir() / (name + ".safetensors")).string());
  torch::NoGradGuard no_grad;
  const auto out = vae->decode(cs.tensor("latent").to(dtype)).to(at::kFloat);
  const auto expected = cs.tensor("image");
  const double err = max_abs_diff(out, expected);
  if (dtype == at::kFloat)
    EXPECT_LE(err, cs.atol("image")) << name;
  else
    EXPECT_LE(err, kBf16RelativeTolerance * test::bf16_error_scale() * expected.abs().max().item<double>()) << name;
}

TEST(VAE, Float32MatchesEveryCase) {
  init_torch_runtime();
  auto vae = load_vae(vae_dir().string(), at::kFloat, at::kCPU);
  EXPECT_EQ(vae->downsample_factor(), 2);
  EXPECT_DOUBLE_EQ(vae->scaling_factor(), 0.18215);
  expect_encode_case(vae, "case_encode_square", at::kFloat);
  expect_encode_case(vae, "case_encode_nonsquare", at::kFloat);
  expect_decode_case(vae, "case_decode_square", at::kFloat);
  expect_decode_case(vae, "case_decode_nonsquare", at::kFloat);
}

TEST(VAE, IntermediatesMatch) {
  init_torch_runtime();
  auto vae = load_vae(vae_dir().string(), at::kFloat, at::kCPU);
  std::map<std::string, at::Tensor> inter;
  vae->capture_intermediates(&inter);
  CaseFile enc((vae_dir() / "case_encode_square.safetensors").string());
  CaseFile dec((vae_dir() / "case_decode_square.safetensors").string());
  torch::NoGradGuard no_grad;
  vae->encode(enc.tensor("image"));
  vae->decode(dec.tensor("latent"));
  vae->capture_intermediates(nullptr);
  int compared = 0;
  for (const CaseFile* cs : {&enc, &dec})
    for (const auto& v : cs->file().tensors()) {
      if (v.name.rfind("intermediate.", 0) != 0) continue;
      const std::string module = v.name.substr(13);
      ASSERT_TRUE(inter.count(module)) << module;
      EXPECT_LE(max_abs_diff(inter[module], cs->tensor(v.name)), 1e-4) << module;
      ++compared;
    }
  EXPECT_EQ(compared, 8);
}

TEST(VAE, Bfloat16StaysWithinTheMeasuredTolerance) {
  init_torch_runtime();
  auto vae = load_vae(vae_dir().string(), at::kBFloat16, at::kCPU);
  expect_encode_case(vae, "case_encode_square", at::kBFloat16);
  expect_encode_case(vae, "case_encode_nonsquare", at::kBFloat16);
  expect_decode_case(vae, "case_decode_square", at::kBFloat16);
  expect_decode_case(vae, "case_decode_nonsquare", at::kBFloat16);
}

TEST(VAE, LegacyAttentionNamesMapToTheCurrentOnes) {
  EXPECT_EQ(vae_legacy_name("encoder.mid_block.attentions.0.query.weight"), "encoder.mid_block.attentions.0.to_q.weight");
  EXPECT_EQ(vae_legacy_name("decoder.mid_block.attentions.0.proj_attn.bias"),
            "decoder.mid_block.attentions.0.to_out.0.bias");
  EXPECT_EQ(vae_legacy_name("decoder.mid_block.attentions.0.v.weight"), "decoder.mid_block.attentions.0.to_v.weight");
  EXPECT_EQ(vae_legacy_name("encoder.mid_block.attentions.0.proj_out.weight"),
            "encoder.mid_block.attentions.0.to_out.0.weight");
  EXPECT_EQ(vae_legacy_name("encoder.down_blocks.0.resnets.0.conv1.weight"), "encoder.down_blocks.0.resnets.0.conv1.weight");
  EXPECT_EQ(vae_legacy_name("encoder.mid_block.attentions.0.group_norm.weight"),
            "encoder.mid_block.attentions.0.group_norm.weight");
}

TEST(VAE, OldCheckpointWithLdmStyleConvAttentionLoadsAndMatches) {
  // Rewrite the fixture's weights the way an LDM-converted checkpoint stores them: q/k/v/
  // proj_out as 1x1 convs [C, C, 1, 1]; the decoded image must be unchanged.
  init_torch_runtime();
  auto src = SafetensorsFile::open((vae_dir() / "diffusion_pytorch_model.safetensors").string());
  SafetensorsWriter w;
  const std::map<std::string, std::string> old = {{"to_q", "q"}, {"to_k", "k"}, {"to_v", "v"}, {"to_out.0", "proj_out"}};
  int renamed = 0;
  for (const auto& v : src->tensors()) {
    std::string name = v.name;
    std::vector<std::int64_t> shape = v.shape;
    for (const auto& [now, before] : old) {
      const std::string key = "attentions.0." + now + ".";
      const auto pos = name.find(key);
      if (pos == std::string::npos) continue;
      name = name.substr(0, pos) + "attentions.0." + before + "." + name.substr(pos + key.size());
      if (shape.size() == 2) shape = {shape[0], shape[1], 1, 1};
      ++renamed;
    }
    w.add(name, v.dtype, shape, v.data, v.nbytes);
  }
  EXPECT_EQ(renamed, 16);  // 4 layers x weight/bias x encoder/decoder
  const auto dir = test::temp_dir("vae_legacy");
  fs::copy_file(vae_dir() / "config.json", dir / "config.json", fs::copy_options::overwrite_existing);
  w.write((dir / "diffusion_pytorch_model.safetensors").string());
  auto vae = load_vae(dir.string(), at::kFloat, at::kCPU);
  expect_decode_case(vae, "case_decode_square", at::kFloat);
}

TEST(VAE, WrongShapesAreErrors) {
  init_torch_runtime();
  auto vae = load_vae(vae_dir().string(), at::kFloat, at::kCPU);
  torch::NoGradGuard no_grad;
  EXPECT_THROW(vae->encode(at::zeros({1, 3, 31, 32})), Error);  // not a multiple of 2
  EXPECT_THROW(vae->encode(at::zeros({1, 4, 32, 32})), Error);
  EXPECT_THROW(vae->decode(at::zeros({1, 3, 8, 8})), Error);
}

}  // namespace
}  // namespace texture::diffusion
