// DeepCache feature caching (nn/diffusion/deep_cache.h) against the authors' DeepCacheSDHelper
// (tests/fixtures/deepcache, scripts/fixtures/deepcache_fixtures.py): img2img loops with the
// depth and the inpainting UNet for several intervals and branches, and TEXTure's sampling loop
// (keep-region blending, checkerboard, interleaved inpainting steps). Each fixture also holds
// the uncached rollout, which differs from the cached one by far more than the tolerance, so
// these tests fail when the cache is not used. Plus: interval 1 is bit-identical to no cache,
// and a cached step never touches the deep blocks' weights (they are NaN-poisoned).
#include "nn/diffusion/deep_cache.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <torch/utils.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "core/error.h"
#include "core/method_config.h"
#include "nn/tools/case_file.h"
#include "nn/diffusion/depth2img.h"
#include "nn/diffusion/runtime.h"
#include "nn/diffusion/schedulers.h"
#include "nn/diffusion/texture_sampler.h"
#include "nn/diffusion/unet.h"
#include "nn/diffusion/vae.h"
#include "support/test_support.h"

namespace texture::diffusion {
namespace {
namespace fs = std::filesystem;

// float32 C++ vs float32 PyTorch, after up to 15 guided steps of a random-weight UNet (guidance
// 7.5 amplifies the per-call rounding differences, ~1e-6): measured 8e-6 to 5.0e-5 on these
// cases (max_latent_diff in --gtest_output=xml); the bound is 4x the worst.
constexpr double kLatentTolerance = 2e-4;

fs::path fixtures() { return test::source_dir() / "tests" / "fixtures" / "deepcache"; }

struct Models {
  UNet2DConditionModel depth{nullptr}, inpaint{nullptr};
  AutoencoderKL vae{nullptr};
  Models() {
    init_torch_runtime(1);
    depth = load_unet((fixtures() / "unet_depth").string(), at::kFloat, at::kCPU, 5);
    inpaint = load_unet((fixtures() / "unet_inpaint").string(), at::kFloat, at::kCPU, 9);
    vae = load_vae((fixtures() / "vae").string(), at::kFloat, at::kCPU);
  }
};
Models& models() {
  static Models m;
  return m;
}

int meta_int(const CaseFile& c, const std::string& key) { return std::stoi(c.file().metadata().at(key)); }
double meta_number(const CaseFile& c, const std::string& key) { return std::stod(c.file().metadata().at(key)); }

std::unique_ptr<Scheduler> fixture_scheduler(const std::string& kind) {
  return make_scheduler(SchedulerConfig::load((fixtures() / "scheduler").string()).with_class(kind));
}

std::vector<std::int64_t> as_ids(const at::Tensor& t) {
  const auto v = t.to(at::kLong).contiguous();
  return std::vector<std::int64_t>(v.data_ptr<std::int64_t>(), v.data_ptr<std::int64_t>() + v.numel());
}

struct Rollout {
  std::vector<at::Tensor> latents, unet_out;
  std::vector<std::int64_t> full;
};

// diffusers' depth2img loop over the case's timesteps; `cache` null = plain forward() calls.
Rollout run_img2img(const CaseFile& c, UNet2DConditionModelImpl& unet, Scheduler& sched, FeatureCache* cache) {
  torch::NoGradGuard no_grad;
  sched.set_timesteps(meta_int(c, "num_inference_steps"));
  const auto ts = as_ids(c.tensor("timesteps"));
  const at::Tensor extra = c.tensor("extra");
  Rollout r;
  SamplingHooks hooks;
  hooks.choose_unet = [&](std::int64_t, std::int64_t) { return UNetCall{&unet, at::cat({extra, extra})}; };
  hooks.after_step = [&](std::int64_t, std::int64_t, const at::Tensor& raw, const at::Tensor&, const at::Tensor& lat) {
    r.unet_out.push_back(raw);
    r.latents.push_back(lat);
    r.full.push_back(!cache || cache->last_was_full() ? 1 : 0);
  };
  hooks.feature_cache = cache;
  run_guided_loop(sched, ts, c.tensor("latents_start"), c.tensor("prompt_embeds"), meta_number(c, "guidance_scale"),
                  hooks);
  return r;
}

class DeepCacheImg2Img : public ::testing::TestWithParam<std::string> {};

TEST_P(DeepCacheImg2Img, MatchesTheAuthorsHelper) {
  CaseFile c((fixtures() / (GetParam() + ".safetensors")).string());
  auto& unet = GetParam().rfind("inpaint", 0) == 0 ? models().inpaint : models().depth;
  auto sched = fixture_scheduler(c.file().metadata().at("scheduler"));
  FeatureCache cache(meta_int(c, "cache_interval"), meta_int(c, "cache_branch"), *sched);
  const Rollout r = run_img2img(c, *unet, *sched, &cache);

  EXPECT_EQ(r.full, as_ids(c.tensor("full_pass")));
  const at::Tensor expected = c.tensor("step_latents"), uncached = c.tensor("step_latents_uncached");
  ASSERT_EQ(static_cast<std::int64_t>(r.latents.size()), expected.size(0));
  const at::Tensor got = at::stack(r.latents);
  const double err = max_abs_diff(got, expected);
  RecordProperty("max_latent_diff", std::to_string(err));  // the margin, in --gtest_output=xml
  EXPECT_LE(err, kLatentTolerance);
  EXPECT_LE(max_abs_diff(at::stack(r.unet_out), c.tensor("step_unet_out")), 5 * kLatentTolerance);
  // The fixture tells caching apart: the uncached rollout is far outside the tolerance.
  EXPECT_GT(max_abs_diff(expected, uncached), 100 * kLatentTolerance);
  EXPECT_EQ(cache.full_passes() + cache.cached_passes(), expected.size(0));
  EXPECT_GT(cache.cached_passes(), 0);
}

INSTANTIATE_TEST_SUITE_P(Cases, DeepCacheImg2Img,
                         ::testing::Values("img2img_pndm_interval3_branch0", "img2img_dpm_interval3_branch0",
                                           "img2img_dpm_interval2_branch4", "img2img_dpm_interval4_branch11",
                                           "inpaint_dpm_interval3_branch2"));

TEST(DeepCache, IntervalOneIsBitIdenticalToNoCache) {
  CaseFile c((fixtures() / "img2img_dpm_interval3_branch0.safetensors").string());
  auto s1 = fixture_scheduler("dpmsolver++"), s2 = fixture_scheduler("dpmsolver++");
  FeatureCache off(1, 0, *s2);
  const Rollout plain = run_img2img(c, *models().depth, *s1, nullptr);
  const Rollout one = run_img2img(c, *models().depth, *s2, &off);
  ASSERT_EQ(plain.latents.size(), one.latents.size());
  for (std::size_t i = 0; i < plain.latents.size(); ++i) {
    EXPECT_TRUE(at::equal(plain.latents[i], one.latents[i])) << "step " << i;
    EXPECT_TRUE(at::equal(plain.unet_out[i], one.unet_out[i])) << "step " << i;
  }
  EXPECT_EQ(off.cached_passes(), 0);
  EXPECT_EQ(off.full_passes(), static_cast<std::int64_t>(plain.latents.size()));
}

TEST(DeepCache, TextureSamplerMatchesTheReferenceLoop) {
  // TEXTure's img2img_step with both UNets cached: blending before every depth step, the
  // checkerboard mask for the first half, inpainting steps 5-8 (each switch forces a full pass).
  torch::NoGradGuard no_grad;
  CaseFile c((fixtures() / "texture_dpm_interval3_branch0.safetensors").string());
  auto& m = models();
  TextureSamplerInputs in;
  in.text_embeddings = c.tensor("prompt_embeds");
  in.image = c.tensor("image");
  in.depth_latent = c.tensor("depth_latent");
  in.update_mask = c.tensor("update_mask");
  in.check_mask = c.tensor("check_mask");
  in.image_size = meta_int(c, "image_size");
  in.latent_size = meta_int(c, "latent_size");
  in.posterior_noise = c.tensor("posterior_noise");
  in.masked_posterior_noise = c.tensor("masked_posterior_noise");
  in.noise = c.tensor("noise");
  in.latents_init = c.tensor("latents_init");
  TextureSamplerOptions o;
  o.guidance_scale = meta_number(c, "guidance_scale");
  o.num_inference_steps = meta_int(c, "num_inference_steps");
  o.use_inpaint = true;
  o.inpaint_first_iter = meta_int(c, "inpaint_first_iter");
  o.inpaint_last_iter = meta_int(c, "inpaint_last_iter");
  o.check_mask_fraction = meta_number(c, "checkerboard_fraction");
  o.cache_interval = meta_int(c, "cache_interval");
  o.cache_branch = meta_int(c, "cache_branch");
  auto sched = fixture_scheduler("dpmsolver++");
  const auto r = texture_img2img_step({m.depth.get(), m.inpaint.get(), m.vae.get()}, *sched, in, o, {}, true);

  EXPECT_EQ(r.trace.timesteps, as_ids(c.tensor("timesteps")));
  EXPECT_EQ(r.trace.unet, as_ids(c.tensor("unet")));
  EXPECT_EQ(r.trace.full_pass, as_ids(c.tensor("full_pass")));
  EXPECT_LE(max_abs_diff(r.intermediates.at("step_latents").squeeze(1), c.tensor("step_latents").squeeze(1)),
            kLatentTolerance);
  const double err = max_abs_diff(r.latents, c.tensor("latents"));
  RecordProperty("max_latent_diff", std::to_string(err));
  EXPECT_LE(err, kLatentTolerance);
  EXPECT_LE(max_abs_diff(r.decoded, c.tensor("decoded")), 5 * kLatentTolerance);
  EXPECT_GT(max_abs_diff(c.tensor("step_latents"), c.tensor("step_latents_uncached")), 100 * kLatentTolerance);
  EXPECT_EQ(r.full_unet_passes + r.cached_unet_passes, static_cast<std::int64_t>(r.trace.timesteps.size()));
  const auto full = as_ids(c.tensor("full_pass"));
  EXPECT_EQ(r.cached_unet_passes, std::count(full.begin(), full.end(), 0));
}

// Sets every parameter under the given module-name prefixes to NaN; returns how many tensors.
int poison(UNet2DConditionModelImpl& unet, const std::vector<std::string>& prefixes) {
  torch::NoGradGuard no_grad;
  int n = 0;
  for (auto& p : unet.named_parameters(true))
    for (const auto& prefix : prefixes)
      if (p.key().rfind(prefix, 0) == 0) {
        p.value().fill_(std::nan(""));
        ++n;
        break;
      }
  return n;
}

struct PoisonCase {
  int branch;
  std::vector<std::string> deep;  // what a cached step of this branch must not run
};

class DeepCacheShallowBranch : public ::testing::TestWithParam<PoisonCase> {};

TEST_P(DeepCacheShallowBranch, ACachedStepNeverRunsTheDeepBlocks) {
  // A full pass with intact weights, then every weight a cached step must not use set to NaN:
  // the cached step's output must be finite and equal to the one with intact weights.
  torch::NoGradGuard no_grad;
  init_torch_runtime(1);
  const auto& param = GetParam();
  auto unet = load_unet((fixtures() / "unet_depth").string(), at::kFloat, at::kCPU, 5);
  CaseFile c((fixtures() / "img2img_dpm_interval3_branch0.safetensors").string());
  const at::Tensor x =
      at::cat({c.tensor("latents_start").repeat({2, 1, 1, 1}), at::cat({c.tensor("extra"), c.tensor("extra")})}, 1);
  const at::Tensor ehs = c.tensor("prompt_embeds");
  const at::Tensor t0 = at::full({1}, 901, at::kLong), t1 = at::full({1}, 801, at::kLong);
  const CacheBranch branch = CacheBranch::from_id(param.branch);
  DeepCacheFeatures features;
  const at::Tensor full = unet->forward_deep_cache(x, t0, ehs, branch, features, true);
  EXPECT_TRUE(at::equal(full, unet->forward(x, t0, ehs))) << "a full pass is forward()";
  DeepCacheFeatures kept = features;
  const at::Tensor cached = unet->forward_deep_cache(x * 0.9, t1, ehs, branch, kept, false);
  ASSERT_GT(poison(*unet, param.deep), 0);
  DeepCacheFeatures again = features;
  const at::Tensor poisoned = unet->forward_deep_cache(x * 0.9, t1, ehs, branch, again, false);
  EXPECT_TRUE(at::isfinite(poisoned).all().item<bool>());
  EXPECT_TRUE(at::equal(poisoned, cached));
  // And the poison reaches the output of a full pass (the test can fail).
  DeepCacheFeatures unused;
  EXPECT_FALSE(at::isfinite(unet->forward_deep_cache(x, t0, ehs, branch, unused, true)).all().item<bool>());
}

INSTANTIATE_TEST_SUITE_P(
    Branches, DeepCacheShallowBranch,
    ::testing::Values(
        // Branch 0 (the authors' default): conv_in, up_blocks.3's last resnet + attention, conv_out.
        PoisonCase{
            0,
            {"down_blocks.", "mid_block.", "up_blocks.0.", "up_blocks.1.", "up_blocks.2.", "up_blocks.3.resnets.0.",
             "up_blocks.3.resnets.1.", "up_blocks.3.attentions.0.", "up_blocks.3.attentions.1."}},
        // Branch 2: level 0, layer 2: down_blocks.0's resnets (not its downsampler), all of up_blocks.3.
        PoisonCase{2,
                   {"down_blocks.0.downsamplers.", "down_blocks.1.", "down_blocks.2.", "down_blocks.3.", "mid_block.",
                    "up_blocks.0.", "up_blocks.1.", "up_blocks.2."}},
        // Branch 4: level 1, layer 1: down_blocks.0 and down_blocks.1's first layer run.
        PoisonCase{4,
                   {"down_blocks.1.resnets.1.", "down_blocks.1.attentions.1.", "down_blocks.1.downsamplers.",
                    "down_blocks.2.", "down_blocks.3.", "mid_block.", "up_blocks.0.", "up_blocks.1.",
                    "up_blocks.2.resnets.0.", "up_blocks.2.attentions.0."}}));

TEST(DeepCache, BadSettingsAreErrors) {
  auto sched = fixture_scheduler("dpmsolver++");
  EXPECT_THROW(FeatureCache(0, 0, *sched), Error);
  EXPECT_THROW(CacheBranch::from_id(-1), Error);
  EXPECT_THROW(CacheBranch::from_id(12).check(models().depth->config()), Error);  // 4 levels: 0-11
  EXPECT_NO_THROW(CacheBranch::from_id(11).check(models().depth->config()));
  MethodConfig config;
  EXPECT_THROW(from_json(nlohmann::json::parse(R"({"diffusion": {"cache_interval": 0}})"), config), Error);
  EXPECT_THROW(from_json(nlohmann::json::parse(R"({"diffusion": {"vae": "small"}})"), config), Error);
  from_json(nlohmann::json::parse(R"({"diffusion": {"cache_interval": 3, "cache_branch": 2, "vae": "tiny"}})"), config);
  EXPECT_EQ(config.diffusion.cache_interval, 3);
  EXPECT_EQ(config.diffusion.cache_branch, 2);
  EXPECT_EQ(config.diffusion.vae, "tiny");
}

}  // namespace
}  // namespace texture::diffusion
