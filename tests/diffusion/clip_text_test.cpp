// CLIPTextModel against the clip_text_gelu / clip_text_quick_gelu fixtures (transformers 4.36):
// last_hidden_state, every hidden state and the pooler within the fixture's tolerances, the
// float64 twins to ~1e-10 in float64, and bf16 running.
#include "nn/diffusion/clip_text.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <torch/utils.h>

#include "core/error.h"
#include "nn/tools/case_file.h"
#include "support/test_support.h"

namespace texture::diffusion {
namespace {

namespace fs = std::filesystem;

void check_model(const std::string& name) {
  const fs::path dir = test::reference_dir() / name;
  torch::NoGradGuard no_grad;
  CaseFile c((dir / "case_random_ids.safetensors").string());
  const auto ids = c.tensor("input_ids");
  auto model = load_clip_text(dir.string(), at::kFloat, at::kCPU);
  EXPECT_EQ(model->config().hidden_act, name == "clip_text_gelu" ? "gelu" : "quick_gelu");
  const auto out = model->forward_all(ids);
  EXPECT_LE(max_abs_diff(out.last_hidden_state, c.tensor("last_hidden_state")), c.atol("last_hidden_state"));
  ASSERT_EQ(out.hidden_states.size(), static_cast<std::size_t>(model->config().num_hidden_layers + 1));
  for (std::size_t i = 0; i < out.hidden_states.size(); ++i) {
    const std::string key = "hidden_states." + std::to_string(i);
    EXPECT_LE(max_abs_diff(out.hidden_states[i], c.tensor(key)), c.atol(key)) << key;
  }
  EXPECT_LE(max_abs_diff(out.pooler_output, c.tensor("pooler_output")), c.atol("pooler_output"));
  // forward() is what painting calls: it keeps no hidden states, and must still match.
  EXPECT_LE(max_abs_diff(model->forward(ids), c.tensor("last_hidden_state")), c.atol("last_hidden_state"));
  EXPECT_TRUE(model->forward_all(ids, /*keep_hidden_states=*/false).hidden_states.empty());

  // float64: the reference's float64 twin to float64 rounding.
  auto model64 = load_clip_text(dir.string(), at::kDouble, at::kCPU);
  const auto out64 = model64->forward_all(ids);
  EXPECT_LE(max_abs_diff(out64.last_hidden_state, c.tensor("last_hidden_state__f64", at::kDouble)), 1e-10);
  EXPECT_LE(max_abs_diff(out64.pooler_output, c.tensor("pooler_output__f64", at::kDouble)), 1e-10);

  // bf16 must run; its error against float32 is a few bf16 ulps of values of size ~3.
  auto model16 = load_clip_text(dir.string(), at::kBFloat16, at::kCPU);
  const auto h16 = model16->forward(ids).to(at::kFloat);
  EXPECT_TRUE(h16.isfinite().all().item<bool>());
  EXPECT_LE(max_abs_diff(h16, c.tensor("last_hidden_state")), 0.25);
}

TEST(CLIPTextModel, GeluFixture) { check_model("clip_text_gelu"); }
TEST(CLIPTextModel, QuickGeluFixture) { check_model("clip_text_quick_gelu"); }

TEST(CLIPTextModel, RejectsBadInputAndFolders) {
  torch::NoGradGuard no_grad;
  const fs::path dir = test::reference_dir() / "clip_text_gelu";
  auto model = load_clip_text(dir.string(), at::kFloat, at::kCPU);
  EXPECT_THROW(model->forward(at::full({1, 3}, 5000, at::kLong)), Error);  // id >= vocab 1000
  EXPECT_THROW(model->forward(at::zeros({1, 78}, at::kLong)), Error);      // longer than 77
  EXPECT_THROW(model->forward(at::zeros({3}, at::kLong)), Error);
  // A UNet folder is not a text encoder.
  EXPECT_THROW(load_clip_text((test::reference_dir() / "unet_depth").string(), at::kFloat, at::kCPU), Error);
  EXPECT_THROW(load_clip_text(test::temp_dir("clip_missing").string(), at::kFloat, at::kCPU), Error);
}

}  // namespace
}  // namespace texture::diffusion
