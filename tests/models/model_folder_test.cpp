// Model folders: a diffusers folder by path, the Hugging Face cache layout by repo id (offline),
// fp16 weight variants, and a clear Error for every wrong folder.
#include "models/model_folder.h"

#include <cstdlib>
#include <fstream>

#include <gtest/gtest.h>

#include "core/error.h"
#include "support/test_support.h"

namespace texture::models {
namespace {

namespace fs = std::filesystem;

void touch(const fs::path& p, const std::string& text = "{}") {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

// A structurally complete folder (contents are not read here, only their presence and the
// two JSON files the resolver parses).
void make_model(const fs::path& root, const std::string& pipeline = "StableDiffusionDepth2ImgPipeline",
                int in_channels = 5, bool fp16 = false) {
  touch(root / "model_index.json",
        "{\"_class_name\": \"" + pipeline +
            "\", \"unet\": [\"diffusers\", \"UNet2DConditionModel\"], \"vae\": [\"diffusers\", \"AutoencoderKL\"], "
            "\"text_encoder\": [\"transformers\", \"CLIPTextModel\"], \"tokenizer\": [\"transformers\", \"CLIPTokenizer\"], "
            "\"scheduler\": [\"diffusers\", \"PNDMScheduler\"], \"depth_estimator\": [null, null]}");
  const std::string v = fp16 ? ".fp16" : "";
  touch(root / "unet/config.json", "{\"in_channels\": " + std::to_string(in_channels) + "}");
  touch(root / ("unet/diffusion_pytorch_model" + v + ".safetensors"));
  touch(root / "vae/config.json");
  touch(root / ("vae/diffusion_pytorch_model" + v + ".safetensors"));
  touch(root / "text_encoder/config.json");
  touch(root / ("text_encoder/model" + v + ".safetensors"));
  touch(root / "tokenizer/vocab.json");
  touch(root / "tokenizer/merges.txt", "#version: 0.2\n");
  touch(root / "scheduler/scheduler_config.json");
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ModelFolder, OpensADiffusersFolder) {
  const fs::path root = test::temp_dir("mf_ok") / "sd2-depth";
  make_model(root);
  const auto m = ModelFolder::open(root.string(), "StableDiffusionDepth2ImgPipeline", 5);
  EXPECT_EQ(m.pipeline, "StableDiffusionDepth2ImgPipeline");
  EXPECT_EQ(fs::path(m.unet), root / "unet");
  EXPECT_EQ(fs::path(m.tokenizer), root / "tokenizer");
  EXPECT_EQ(fs::path(m.scheduler), root / "scheduler");
  // fp16 variants are accepted too.
  const fs::path half = test::temp_dir("mf_fp16") / "m";
  make_model(half, "StableDiffusionInpaintPipeline", 9, /*fp16=*/true);
  EXPECT_NO_THROW(ModelFolder::open(half.string(), "StableDiffusionInpaintPipeline", 9));
}

TEST(ModelFolder, ResolvesRepoIdsInTheHuggingFaceCache) {
  const fs::path home = test::temp_dir("mf_hf");
  const fs::path repo = home / "hub" / "models--stabilityai--stable-diffusion-2-depth";
  make_model(repo / "snapshots" / "abc123");
  make_model(repo / "snapshots" / "def456");
  touch(repo / "refs" / "main", "abc123\n");
  touch(repo / "refs" / "v2", "def456");
  ::unsetenv("HF_HUB_CACHE");
  ::unsetenv("HUGGINGFACE_HUB_CACHE");
  ::setenv("HF_HOME", home.c_str(), 1);
  EXPECT_EQ(fs::path(hf_hub_cache_dir()), home / "hub");
  EXPECT_EQ(fs::path(ModelFolder::open("stabilityai/stable-diffusion-2-depth").root), repo / "snapshots" / "abc123");
  EXPECT_EQ(fs::path(resolve_model_location("stabilityai/stable-diffusion-2-depth@v2")), repo / "snapshots" / "def456");
  EXPECT_EQ(fs::path(resolve_model_location("stabilityai/stable-diffusion-2-depth@def456")),
            repo / "snapshots" / "def456");
  const auto missing = error_of([] { resolve_model_location("stabilityai/stable-diffusion-2-inpainting"); });
  EXPECT_NE(missing.find("models--stabilityai--stable-diffusion-2-inpainting"), std::string::npos) << missing;
  EXPECT_FALSE(error_of([] { resolve_model_location("stabilityai/stable-diffusion-2-depth@nope"); }).empty());
  ::unsetenv("HF_HOME");
}

TEST(ModelFolder, WrongFoldersAreClearErrors) {
  const fs::path base = test::temp_dir("mf_bad");
  // Not a model at all.
  EXPECT_NE(error_of([&] { ModelFolder::open((base / "nothing-here").string()); }).find("no such folder"),
            std::string::npos);
  fs::create_directories(base / "empty");
  EXPECT_NE(error_of([&] { ModelFolder::open((base / "empty").string()); }).find("model_index.json"), std::string::npos);
  // A component folder instead of the model folder.
  make_model(base / "m");
  EXPECT_NE(error_of([&] { ModelFolder::open((base / "m" / "unet").string()); }).find("one component folder"),
            std::string::npos);
  // The wrong pipeline kind and a 4-channel UNet where a depth UNet is required.
  make_model(base / "txt2img", "StableDiffusionPipeline", 4);
  EXPECT_NE(error_of([&] { ModelFolder::open((base / "txt2img").string(), "StableDiffusionDepth2ImgPipeline"); })
                .find("is a StableDiffusionPipeline, expected StableDiffusionDepth2ImgPipeline"),
            std::string::npos);
  EXPECT_NE(error_of([&] { ModelFolder::open((base / "txt2img").string(), "", 5); }).find("in_channels is 4"),
            std::string::npos);
  // A missing config and pickle-only weights.
  make_model(base / "noconfig");
  fs::remove(base / "noconfig" / "vae" / "config.json");
  EXPECT_NE(error_of([&] { ModelFolder::open((base / "noconfig").string()); }).find("vae/config.json"), std::string::npos);
  make_model(base / "pickle");
  fs::remove(base / "pickle" / "unet" / "diffusion_pytorch_model.safetensors");
  touch(base / "pickle" / "unet" / "diffusion_pytorch_model.bin");
  EXPECT_NE(error_of([&] { ModelFolder::open((base / "pickle").string()); }).find("pickle"), std::string::npos);
  make_model(base / "badindex");
  touch(base / "badindex" / "model_index.json", "{not json");
  EXPECT_NE(error_of([&] { ModelFolder::open((base / "badindex").string()); }).find("not valid JSON"), std::string::npos);
  EXPECT_FALSE(error_of([] { resolve_model_location("../../etc"); }).empty());
}

}  // namespace
}  // namespace texture::models
