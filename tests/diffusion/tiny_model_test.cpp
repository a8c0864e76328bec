// make_random_model writes a complete diffusers folder that every loader reads like a
// downloaded one: UNet of the right kind, VAE with SD's 1/8 latent, text encoder, tokenizer.
#include <gtest/gtest.h>
#include <set>

#include <filesystem>
#include <fstream>

#include <ATen/ATen.h>
#include <nlohmann/json.hpp>
#include <torch/utils.h>

#include "core/error.h"
#include "nn/diffusion/clip_text.h"
#include "nn/diffusion/runtime.h"
#include "nn/diffusion/tiny_model.h"
#include "models/tokenizer.h"
#include "nn/diffusion/unet.h"
#include "nn/diffusion/vae.h"
#include "support/test_support.h"

namespace texture::diffusion {
namespace {
using namespace texture::models;
namespace fs = std::filesystem;

nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

TEST(TinyModel, DepthFolderLoadsAndRuns) {
  init_torch_runtime();
  const auto dir = test::temp_dir("tiny_depth");
  make_random_model(dir.string(), {ModelKind::Depth, false, 4});
  for (const char* f : {"model_index.json", "unet/config.json", "unet/diffusion_pytorch_model.safetensors",
                        "vae/config.json", "vae/diffusion_pytorch_model.safetensors", "text_encoder/config.json",
                        "text_encoder/model.safetensors", "tokenizer/vocab.json", "tokenizer/merges.txt",
                        "scheduler/scheduler_config.json"})
    EXPECT_TRUE(fs::is_regular_file(dir / f)) << f;
  EXPECT_EQ(read_json(dir / "model_index.json")["_class_name"], "StableDiffusionDepth2ImgPipeline");
  EXPECT_EQ(read_json(dir / "scheduler/scheduler_config.json")["_class_name"], "PNDMScheduler");

  auto unet = load_unet((dir / "unet").string(), at::kFloat, at::kCPU, 5);
  auto vae = load_vae((dir / "vae").string(), at::kFloat, at::kCPU);
  auto te = load_clip_text((dir / "text_encoder").string(), at::kFloat, at::kCPU);
  EXPECT_EQ(vae->downsample_factor(), 8);

  const auto tok = ClipTokenizer::load((dir / "tokenizer").string());
  const auto ids = tok.tokenize_padded("a photo of the cat", TokenizerMode::HfSd2);
  ASSERT_EQ(ids.size(), 77u);
  EXPECT_EQ(ids[0], tok.start_id());
  // "a</w>" "photo</w>" "of</w>" "the</w>" "cat</w>": the merges turn every word into one token.
  EXPECT_EQ(ids[6], tok.end_id());
  EXPECT_EQ(ids[7], 0);  // SD2 padding with "!" = id 0
  EXPECT_EQ(static_cast<std::int64_t>(tok.vocab_size()), te->config().vocab_size);

  torch::NoGradGuard no_grad;
  auto ids_t = at::tensor(ids, at::TensorOptions().dtype(at::kLong)).view({1, 77});
  auto ctx = te->forward(ids_t);
  auto image = at::rand({1, 3, 64, 64}) * 2 - 1;
  auto latents = vae->encode(image).mean * vae->scaling_factor();
  EXPECT_EQ(latents.sizes(), (at::IntArrayRef{1, 4, 8, 8}));
  auto depth = at::rand({1, 1, 8, 8});
  auto eps = unet->forward(at::cat({latents, depth}, 1), at::full({1}, 981, at::kLong), ctx);
  EXPECT_EQ(eps.sizes(), (at::IntArrayRef{1, 4, 8, 8}));
  EXPECT_TRUE(at::isfinite(eps).all().item<bool>());
  EXPECT_GT(eps.std().item<double>(), 1e-3);  // random weights, not zeros
  auto decoded = vae->decode(latents / vae->scaling_factor());
  EXPECT_EQ(decoded.sizes(), image.sizes());
}

TEST(TinyModel, InpaintFolderHasANineChannelUNetAndSeedsDiffer) {
  const auto a = test::temp_dir("tiny_inpaint_a"), b = test::temp_dir("tiny_inpaint_b");
  make_random_model(a.string(), {ModelKind::Inpaint, false, 0});
  make_random_model(b.string(), {ModelKind::Inpaint, false, 1});
  EXPECT_EQ(read_json(a / "model_index.json")["_class_name"], "StableDiffusionInpaintPipeline");
  auto ua = load_unet((a / "unet").string(), at::kFloat, at::kCPU, 9);
  auto ub = load_unet((b / "unet").string(), at::kFloat, at::kCPU, 9);
  EXPECT_FALSE(at::equal(ua->named_parameters()["conv_in.weight"], ub->named_parameters()["conv_in.weight"]));
  EXPECT_THROW(load_unet((a / "unet").string(), at::kFloat, at::kCPU, 5), Error);
}

TEST(TinyModel, VocabularyHasTheClipLayout) {
  const auto v = tiny_vocabulary();
  EXPECT_EQ(v.tokens.size(), 512 + v.merges.size() + 2);
  EXPECT_EQ(v.tokens[0], "!");
  EXPECT_EQ(v.tokens[256], "!</w>");
  EXPECT_EQ(v.tokens[v.tokens.size() - 2], "<|startoftext|>");
  EXPECT_EQ(v.tokens.back(), "<|endoftext|>");
  // Byte 0x20 (space) maps to U+0120 "Ġ" as in GPT-2 / CLIP.
  EXPECT_NE(std::find(v.tokens.begin(), v.tokens.end(), "\xC4\xA0"), v.tokens.end());
  // Every merge joins two symbols that exist before it.
  for (std::size_t i = 0; i < v.merges.size(); ++i) {
    const auto end = v.tokens.begin() + 512 + static_cast<std::ptrdiff_t>(i);
    EXPECT_NE(std::find(v.tokens.begin(), end, v.merges[i].first), end) << i;
    EXPECT_NE(std::find(v.tokens.begin(), end, v.merges[i].second), end) << i;
  }
}

TEST(TinyModel, FullSizeVocabularyIsPaddedToTheTextEncodersRows) {
  const auto tiny = tiny_vocabulary();
  const auto full = tiny_vocabulary(static_cast<std::size_t>(random_text_config(true, 0).vocab_size));
  ASSERT_EQ(full.tokens.size(), 49408u);
  EXPECT_EQ(full.tokens[49406], "<|startoftext|>");
  EXPECT_EQ(full.tokens[49407], "<|endoftext|>");
  EXPECT_EQ(full.merges, tiny.merges);
  // Every id below the fillers is the tiny vocabulary's, and no token appears twice.
  for (std::size_t i = 0; i + 2 < tiny.tokens.size(); ++i) ASSERT_EQ(full.tokens[i], tiny.tokens[i]) << i;
  std::set<std::string> unique(full.tokens.begin(), full.tokens.end());
  EXPECT_EQ(unique.size(), full.tokens.size());
  // The same prompt gives the same ids below the fillers, the specials at CLIP's ids.
  const fs::path dt = test::temp_dir("tiny_vocab_tiny"), df = test::temp_dir("tiny_vocab_full");
  write_tokenizer_folder(dt.string(), tiny);
  write_tokenizer_folder(df.string(), full);
  const ClipTokenizer tt = ClipTokenizer::load(dt.string()), tf = ClipTokenizer::load(df.string());
  EXPECT_EQ(tf.vocab_size(), 49408u);
  EXPECT_EQ(tf.start_id(), 49406);
  EXPECT_EQ(tf.end_id(), 49407);
  const auto a = tt.encode("a photo of the cat", TokenizerMode::HfSd2);
  EXPECT_EQ(a, tf.encode("a photo of the cat", TokenizerMode::HfSd2));
  EXPECT_LT(a.size(), 10u);  // the merges joined symbols
}

TEST(TinyModel, FullSizeConfigsAreTheSd2Sizes) {
  // Written configs only (building the 865 M-parameter model is a benchmark, not a test).
  const auto u = random_unet_config(ModelKind::Depth, true);
  EXPECT_EQ(u.block_out_channels, (std::vector<std::int64_t>{320, 640, 1280, 1280}));
  EXPECT_EQ(u.in_channels, 5);
  const auto j = u.to_json();
  const auto back = UNetConfig::from_json(j, "x");
  EXPECT_EQ(back.attention_heads, u.attention_heads);
  EXPECT_EQ(back.cross_attention_dim, 1024);
  EXPECT_EQ(random_unet_config(ModelKind::Inpaint, true).in_channels, 9);
  EXPECT_EQ(random_vae_config(true).block_out_channels.back(), 512);
}

}  // namespace
}  // namespace texture::diffusion
