// TEXTure's img2img_step (issue 9) against texture/img2img: the first view (depth UNet only)
// and a later view (checkerboard + 9 inpainting iterations). Traces exactly; latents,
// target_rgb and intermediates within the fixture's tolerances. 51 UNet calls at 32x32 each.
#include "nn/tools/case_inputs.h"
#include "nn/diffusion/texture_sampler.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <torch/utils.h>

#include "core/error.h"
#include "nn/tools/case_file.h"
#include "nn/diffusion/runtime.h"
#include "support/test_support.h"

namespace texture::diffusion {
namespace {

namespace fs = std::filesystem;

struct Models {
  UNet2DConditionModel unet{nullptr}, inpaint{nullptr};
  AutoencoderKL vae{nullptr};
  Models() {
    // One intra-op thread: the suite shares 2 cores with the build, where spinning OpenMP
    // threads run several times slower than one (this is a parity test, not a benchmark).
    init_torch_runtime(1);
    const fs::path r = test::reference_dir();
    unet = load_unet((r / "unet_depth").string(), at::kFloat, at::kCPU, 5);
    inpaint = load_unet((r / "unet_inpaint").string(), at::kFloat, at::kCPU, 9);
    vae = load_vae((r / "vae").string(), at::kFloat, at::kCPU);
  }
};
Models& models() {
  static Models m;
  return m;
}

// The reference's scheduler: PNDMScheduler(0.00085, 0.012, scaled_linear, 1000, steps_offset 1,
// skip_prk_steps), i.e. the SD2 config without timestep_spacing.
std::unique_ptr<Scheduler> reference_scheduler() {
  auto c = SchedulerConfig::load((test::reference_dir() / "schedulers/pndm").string());
  c.timestep_spacing.clear();
  return make_scheduler(c);
}

TextureSamplerInputs inputs_of(const CaseFile& c) { return read_texture_sampler_case(c); }

void check_case(const std::string& file, int expected_inpaint_iters, int expected_check_iters) {
  torch::NoGradGuard no_grad;
  CaseFile c((test::reference_dir() / "texture/img2img" / file).string());
  // Every constant from MethodConfig: the defaults are the reference's.
  const auto o = TextureSamplerOptions::from_config(GuideConfig{}, c.integer("use_inpaint") != 0);
  EXPECT_EQ(o.guidance_scale, c.number("guidance_scale"));
  EXPECT_EQ(o.strength, c.number("strength"));
  EXPECT_EQ(o.num_inference_steps, c.integer("num_inference_steps"));
  EXPECT_EQ(o.check_mask_fraction, c.number("check_mask_iters"));
  auto& m = models();
  auto sched = reference_scheduler();
  int progress_calls = 0;
  const auto res = texture_img2img_step({m.unet.get(), m.inpaint.get(), m.vae.get()}, *sched, inputs_of(c), o,
                                        [&](int, int n) {
                                          ++progress_calls;
                                          EXPECT_EQ(n, 51);
                                        }, true);
  EXPECT_EQ(progress_calls, 51);
  EXPECT_EQ(res.trace.timesteps, c.file().get("trace.timesteps").to_i64());
  EXPECT_EQ(res.trace.unet, c.file().get("trace.unet").to_i64());
  EXPECT_EQ(res.trace.blend, c.file().get("trace.blend").to_i64());
  EXPECT_EQ(res.trace.mask, c.file().get("trace.mask").to_i64());
  int inpaint_iters = 0, check_iters = 0;
  for (std::size_t i = 0; i < res.trace.unet.size(); ++i) {
    inpaint_iters += res.trace.unet[i] == 1;
    check_iters += res.trace.mask[i] == 2;
  }
  EXPECT_EQ(inpaint_iters, expected_inpaint_iters);
  EXPECT_EQ(check_iters, expected_check_iters);
  EXPECT_LE(max_abs_diff(res.latents, c.tensor("latents")), c.atol("latents")) << file;
  EXPECT_LE(max_abs_diff(res.target_rgb, c.tensor("target_rgb")), c.atol("target_rgb")) << file;
  EXPECT_LE(max_abs_diff(res.decoded, c.tensor("intermediate.decoded")), c.atol("intermediate.decoded")) << file;
  for (const auto& [name, t] : res.intermediates) {
    if (name == "step_latents") continue;
    const std::string key = "intermediate." + name;
    ASSERT_TRUE(c.has(key)) << key;
    EXPECT_LE(max_abs_diff(t, c.tensor(key)), c.atol(key)) << file << " " << key;
  }
  const auto sel = c.tensor("intermediate.step_latents_sel_index");
  EXPECT_LE(max_abs_diff(res.intermediates.at("step_latents").index_select(0, sel), c.tensor("intermediate.step_latents_sel")),
            c.atol("intermediate.step_latents_sel"));
}

TEST(TextureSampler, FirstViewFixture) { check_case("case_first_view.safetensors", 0, 0); }
TEST(TextureSampler, LaterViewFixture) { check_case("case_later_view.safetensors", 9, 16); }

TEST(TextureSampler, BadInputsAreErrors) {
  torch::NoGradGuard no_grad;
  CaseFile c((test::reference_dir() / "texture/img2img/case_later_view.safetensors").string());
  auto& m = models();
  auto sched = reference_scheduler();
  const auto o = TextureSamplerOptions::from_config(GuideConfig{}, true);
  auto in = inputs_of(c);
  in.image_size = 60;  // not latent size x VAE factor
  EXPECT_THROW(texture_img2img_step({m.unet.get(), m.inpaint.get(), m.vae.get()}, *sched, in, o), Error);
  in = inputs_of(c);
  in.masked_posterior_noise = at::Tensor();
  EXPECT_THROW(texture_img2img_step({m.unet.get(), m.inpaint.get(), m.vae.get()}, *sched, in, o), Error);
  // Swapped UNets: channel counts are checked before any work.
  EXPECT_THROW(texture_img2img_step({m.inpaint.get(), m.unet.get(), m.vae.get()}, *sched, inputs_of(c), o), Error);
  EXPECT_THROW(texture_img2img_step({m.unet.get(), nullptr, m.vae.get()}, *sched, inputs_of(c), o), Error);
}

TEST(TextureSampler, MissingDrawsComeFromTheSeed) {
  TextureSamplerInputs a, b;
  a.latent_size = b.latent_size = 8;
  a.draw_missing_noise(4, 7, 100);
  b.draw_missing_noise(4, 7, 101);
  EXPECT_TRUE(a.noise.equal(b.noise));            // reseeded: the same for every view
  EXPECT_TRUE(a.latents_init.equal(b.latents_init));
  EXPECT_FALSE(a.posterior_noise.equal(b.posterior_noise));
  EXPECT_FALSE(a.noise.equal(a.latents_init));
  EXPECT_EQ(a.noise.sizes(), at::IntArrayRef({1, 4, 8, 8}));
}

}  // namespace
}  // namespace texture::diffusion
