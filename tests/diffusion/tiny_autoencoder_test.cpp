// The tiny autoencoder (TAESD, diffusers AutoencoderTiny) against diffusers on a small config
// (tests/fixtures/deepcache/taesd, taesd_case.safetensors), the random-weight folders of
// make-tiny-model --kind taesd, and its use by TEXTure's sampler for every encode and decode.
#include "nn/diffusion/tiny_autoencoder.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <torch/utils.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "nn/tools/case_file.h"
#include "nn/diffusion/runtime.h"
#include "nn/diffusion/schedulers.h"
#include "nn/diffusion/texture_sampler.h"
#include "nn/diffusion/unet.h"
#include "support/test_support.h"

namespace texture::diffusion {
namespace {
namespace fs = std::filesystem;

// float32 vs float32 PyTorch through 13 ReLU blocks: measured worst 1.2e-6.
constexpr double kTolerance = 1e-5;

fs::path fixtures() { return test::source_dir() / "tests" / "fixtures" / "deepcache"; }

TEST(TinyAutoencoder, MatchesDiffusersEncodeAndDecode) {
  torch::NoGradGuard no_grad;
  init_torch_runtime(1);
  auto taesd = load_tiny_autoencoder((fixtures() / "taesd").string(), at::kFloat, at::kCPU);
  EXPECT_EQ(taesd->downsample_factor(), 8);
  CaseFile c((fixtures() / "taesd_case.safetensors").string());
  const at::Tensor encoded = taesd->encode(c.tensor("image"));
  EXPECT_LE(max_abs_diff(encoded, c.tensor("encoded")), kTolerance);
  EXPECT_LE(max_abs_diff(taesd->decode(c.tensor("latents")), c.tensor("decoded")), kTolerance);
  EXPECT_LE(max_abs_diff(taesd->decode(encoded), c.tensor("roundtrip")), kTolerance);
  // The pipeline helpers: [0, 1] images, float32 out, scaling factor 1.
  const at::Tensor image01 = (c.tensor("image") + 1) / 2;
  EXPECT_LE(max_abs_diff(encode_tiny_latents(*taesd, image01), c.tensor("encoded")), kTolerance);
  EXPECT_LE(max_abs_diff(decode_tiny_latents(*taesd, c.tensor("latents")), c.tensor("decoded")), kTolerance);
}

TEST(TinyAutoencoder, RandomFoldersLoadInBothSizes) {
  init_torch_runtime(1);
  const fs::path dir = test::temp_dir("taesd_random");
  make_random_tiny_autoencoder(dir.string(), false, 3);
  auto tiny = load_tiny_autoencoder(dir.string(), at::kFloat, at::kCPU);
  EXPECT_EQ(tiny->config().encoder_block_out_channels, (std::vector<std::int64_t>{8, 8, 8, 8}));
  const auto full = random_tiny_autoencoder_config(true);  // TAESD's published sizes
  EXPECT_EQ(full.encoder_block_out_channels, (std::vector<std::int64_t>{64, 64, 64, 64}));
  EXPECT_EQ(full.num_encoder_blocks, (std::vector<std::int64_t>{1, 3, 3, 3}));
  EXPECT_EQ(full.num_decoder_blocks, (std::vector<std::int64_t>{3, 3, 3, 1}));
  TinyAutoencoder model(full);
  std::int64_t params = 0;
  for (const auto& p : model->parameters()) params += p.numel();
  EXPECT_EQ(params, 2445063);  // diffusers AutoencoderTiny() (madebyollin/taesd): 2,445,063
}

TEST(TinyAutoencoder, BadFoldersAreErrors) {
  const fs::path dir = test::temp_dir("taesd_bad");
  std::ofstream(dir / "config.json") << R"({"_class_name": "AutoencoderKL"})";
  EXPECT_THROW(load_tiny_autoencoder(dir.string(), at::kFloat, at::kCPU), Error);
  std::ofstream(dir / "config.json") << R"({"_class_name": "AutoencoderTiny", "act_fn": "silu"})";
  EXPECT_THROW(load_tiny_autoencoder(dir.string(), at::kFloat, at::kCPU), Error);
  std::ofstream(dir / "config.json") << R"({"_class_name": "AutoencoderTiny"})";
  EXPECT_THROW(load_tiny_autoencoder(dir.string(), at::kFloat, at::kCPU), Error);  // no weights
}

TEST(TinyAutoencoder, TheSamplerEncodesAndDecodesWithIt) {
  torch::NoGradGuard no_grad;
  init_torch_runtime(1);
  auto taesd = load_tiny_autoencoder((fixtures() / "taesd").string(), at::kFloat, at::kCPU);
  auto unet = load_unet((fixtures() / "unet_depth").string(), at::kFloat, at::kCPU, 5);
  CaseFile c((fixtures() / "texture_dpm_interval3_branch0.safetensors").string());
  TextureSamplerInputs in;
  in.text_embeddings = c.tensor("prompt_embeds");
  in.image = c.tensor("image");
  in.depth_latent = at::zeros({1, 1, 4, 4});
  in.update_mask = c.tensor("update_mask");
  in.image_size = 32;
  in.latent_size = 4;
  in.draw_missing_noise(4, 0, 1);
  TextureSamplerOptions o;
  o.num_inference_steps = 3;
  auto sched = make_scheduler(SchedulerConfig::load((fixtures() / "scheduler").string()).with_class("dpmsolver++"));
  const auto r = texture_img2img_step({unet.get(), nullptr, nullptr, taesd.get()}, *sched, in, o, {}, true);
  const at::Tensor image_s = at::upsample_bilinear2d(in.image, {32, 32}, false);
  EXPECT_TRUE(at::equal(r.intermediates.at("gt_latents"), encode_tiny_latents(*taesd, image_s)));
  EXPECT_TRUE(at::equal(r.decoded, decode_tiny_latents(*taesd, r.latents)));
}

}  // namespace
}  // namespace texture::diffusion
