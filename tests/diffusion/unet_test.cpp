// UNet2DConditionModel against every unet_depth/ and unet_inpaint/ reference case (float32,
// within each case's stated tolerance), bf16 against the same cases within the measured bf16
// tolerance (docs/PERFORMANCE.md), and the loader's errors for wrong model folders.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <ATen/ATen.h>
#include <nlohmann/json.hpp>
#include <torch/utils.h>

#include "core/error.h"
#include "nn/tools/case_file.h"
#include "nn/diffusion/runtime.h"
#include "nn/diffusion/unet.h"
#include "support/test_support.h"

namespace texture::diffusion {
namespace {
namespace fs = std::filesystem;

const char* kCases[] = {"case_t1", "case_t981", "case_nonsquare", "case_odd_size", "case_batch_timesteps"};

// bf16 (weights and activations) vs the float32 reference, relative to the output's largest
// magnitude. Measured on these cases: 1.7e-2 to 5.0e-2, worst unet_depth/case_t981, whose 1x1
// deepest level makes the GroupNorms rounding-sensitive (docs/PERFORMANCE.md); the bound
// leaves 2x headroom.
constexpr double kBf16RelativeTolerance = 0.1;

fs::path model_dir(const std::string& kind) { return test::reference_dir() / kind; }

at::Tensor run_case(UNet2DConditionModel& unet, const CaseFile& cs, c10::ScalarType dtype) {
  torch::NoGradGuard no_grad;
  auto out =
      unet->forward(cs.tensor("sample").to(dtype), cs.tensor("timestep"), cs.tensor("encoder_hidden_states").to(dtype));
  return out.to(at::kFloat);
}

class UNetFixture : public ::testing::TestWithParam<std::string> {};

TEST_P(UNetFixture, Float32MatchesEveryCase) {
  init_torch_runtime();
  const std::string kind = GetParam();
  auto unet = load_unet(model_dir(kind).string(), at::kFloat, at::kCPU, kind == "unet_depth" ? 5 : 9);
  for (const char* name : kCases) {
    CaseFile cs((model_dir(kind) / (std::string(name) + ".safetensors")).string());
    const auto out = run_case(unet, cs, at::kFloat);
    const double atol = cs.atol("out_sample");
    ASSERT_GT(atol, 0) << name;
    const double err = max_abs_diff(out, cs.tensor("out_sample"));
    EXPECT_LE(err, atol) << kind << "/" << name;
  }
}

TEST_P(UNetFixture, IntermediatesOfTheT981CaseMatch) {
  // Localises a mismatch to a block: every hooked module output of case_t981. The case's
  // own tolerance applies to the output; blocks get 10x of it (they are not listed), relative
  // to the block's magnitude: the tiny config's mid block is a GroupNorm of 2 values a group at
  // 1x1, which stretches another libtorch's float32 rounding (2.16: 1.09e-3 on values up to 1.51,
  // while the output stays within its 1e-4).
  init_torch_runtime();
  const std::string kind = GetParam();
  auto unet = load_unet(model_dir(kind).string(), at::kFloat, at::kCPU);
  CaseFile cs((model_dir(kind) / "case_t981.safetensors").string());
  std::map<std::string, at::Tensor> inter;
  unet->capture_intermediates(&inter);
  run_case(unet, cs, at::kFloat);
  unet->capture_intermediates(nullptr);
  int compared = 0;
  for (const auto& v : cs.file().tensors()) {
    const std::string prefix = "intermediate.";
    if (v.name.rfind(prefix, 0) != 0) continue;
    const std::string module = v.name.substr(prefix.size());
    ASSERT_TRUE(inter.count(module)) << module << " was not captured";
    const at::Tensor expected = cs.tensor(v.name);
    EXPECT_LE(max_abs_diff(inter[module], expected),
              10 * cs.atol("out_sample") * (1 + expected.abs().max().item<double>()))
        << module;
    ++compared;
  }
  EXPECT_GE(compared, 10);
}

TEST_P(UNetFixture, Bfloat16StaysWithinTheMeasuredTolerance) {
  init_torch_runtime();
  const std::string kind = GetParam();
  auto unet = load_unet(model_dir(kind).string(), at::kBFloat16, at::kCPU);
  for (const char* name : kCases) {
    CaseFile cs((model_dir(kind) / (std::string(name) + ".safetensors")).string());
    const auto expected = cs.tensor("out_sample");
    const auto out = run_case(unet, cs, at::kBFloat16);
    const double scale = expected.abs().max().item<double>();
    const double err = max_abs_diff(out, expected);
    EXPECT_LE(err, kBf16RelativeTolerance * test::bf16_error_scale() * scale)
        << kind << "/" << name << " relative " << err / scale;
    // And it is not float32 in disguise: bf16 rounding must show.
    EXPECT_GT(err, 1e-5) << kind << "/" << name;
  }
}

INSTANTIATE_TEST_SUITE_P(Reference, UNetFixture, ::testing::Values("unet_depth", "unet_inpaint"));

// ---- wrong model folders ------------------------------------------------------------------------

nlohmann::json depth_config() {
  std::ifstream in(model_dir("unet_depth") / "config.json");
  return nlohmann::json::parse(in);
}

fs::path folder_with(const std::string& name, const nlohmann::json* config, bool with_weights) {
  const fs::path dir = test::temp_dir(name);
  if (config) std::ofstream(dir / "config.json") << config->dump();
  if (with_weights)
    fs::copy_file(model_dir("unet_depth") / "diffusion_pytorch_model.safetensors",
                  dir / "diffusion_pytorch_model.safetensors", fs::copy_options::overwrite_existing);
  return dir;
}

std::string load_error(const fs::path& dir, std::int64_t required) {
  try {
    load_unet(dir.string(), at::kFloat, at::kCPU, required);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(UNetLoader, MissingConfigIsAClearError) {
  const auto dir = folder_with("unet_no_config", nullptr, true);
  const auto msg = load_error(dir, 0);
  EXPECT_NE(msg.find("config.json"), std::string::npos) << msg;
  EXPECT_NE(msg.find("missing"), std::string::npos) << msg;
}

TEST(UNetLoader, FourChannelUNetWhereADepthUNetIsRequired) {
  auto config = depth_config();
  config["in_channels"] = 4;
  const auto dir = folder_with("unet_4ch", &config, true);
  const auto msg = load_error(dir, 5);
  EXPECT_NE(msg.find("in_channels is 4"), std::string::npos) << msg;
  EXPECT_NE(msg.find("depth"), std::string::npos) << msg;
}

TEST(UNetLoader, InpaintingUNetWhereADepthUNetIsRequired) {
  const auto msg = load_error(model_dir("unet_inpaint"), 5);
  EXPECT_NE(msg.find("in_channels is 9"), std::string::npos) << msg;
}

TEST(UNetLoader, MismatchedTensorShapesNameTheTensor) {
  auto config = depth_config();
  config["cross_attention_dim"] = 48;  // the checkpoint's attn2.to_k is [C, 32]
  const auto dir = folder_with("unet_shape", &config, true);
  const auto msg = load_error(dir, 0);
  EXPECT_NE(msg.find("diffusion_pytorch_model.safetensors"), std::string::npos) << msg;
  EXPECT_NE(msg.find("attn2.to_k.weight"), std::string::npos) << msg;
  EXPECT_NE(msg.find("shape"), std::string::npos) << msg;
}

TEST(UNetLoader, MissingWeightsFileAndUnsupportedOptions) {
  auto config = depth_config();
  const auto dir = folder_with("unet_no_weights", &config, false);
  EXPECT_NE(load_error(dir, 0).find("diffusion_pytorch_model.safetensors"), std::string::npos);
  config["class_embed_type"] = "timestep";
  const auto dir2 = folder_with("unet_class_embed", &config, true);
  EXPECT_NE(load_error(dir2, 0).find("class_embed_type"), std::string::npos);
}

TEST(UNetLoader, WrongInputShapesAreErrorsNotCrashes) {
  init_torch_runtime();
  auto unet = load_unet(model_dir("unet_depth").string(), at::kFloat, at::kCPU);
  torch::NoGradGuard no_grad;
  EXPECT_THROW(unet->forward(at::zeros({1, 4, 8, 8}), at::full({1}, 1L), at::zeros({1, 7, 32})), Error);
  EXPECT_THROW(unet->forward(at::zeros({1, 5, 8, 8}), at::full({1}, 1L), at::zeros({1, 7, 31})), Error);
  EXPECT_THROW(unet->forward(at::zeros({2, 5, 8, 8}), at::full({3}, 1L), at::zeros({2, 7, 32})), Error);
}

}  // namespace
}  // namespace texture::diffusion
