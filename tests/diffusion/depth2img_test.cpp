// The depth2img pipeline against pipeline_depth2img/ (strength 1 and 0.8): every output and
// intermediate within the fixture's tolerance, the timesteps exactly; and the loop's hooks.
#include "nn/tools/case_inputs.h"
#include "nn/diffusion/depth2img.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <torch/utils.h>

#include "core/error.h"
#include "nn/tools/case_file.h"
#include "nn/diffusion/runtime.h"
#include "support/test_support.h"

namespace texture::diffusion {
namespace {
using namespace texture::models;

namespace fs = std::filesystem;

struct Models {
  UNet2DConditionModel unet{nullptr}, inpaint{nullptr};
  AutoencoderKL vae{nullptr};
  CLIPTextModel te{nullptr};
  ClipTokenizer tok = ClipTokenizer::load((test::reference_dir() / "tokenizer/bpe_simple_vocab_16e6.txt.gz").string());
  Models() {
    // One intra-op thread: the suite shares 2 cores with the build, where spinning OpenMP
    // threads run several times slower than one (this is a parity test, not a benchmark).
    init_torch_runtime(1);
    const fs::path r = test::reference_dir();
    unet = load_unet((r / "unet_depth").string(), at::kFloat, at::kCPU, 5);
    inpaint = load_unet((r / "unet_inpaint").string(), at::kFloat, at::kCPU, 9);
    vae = load_vae((r / "vae").string(), at::kFloat, at::kCPU);
    te = load_clip_text((r / "pipeline_depth2img/text_encoder").string(), at::kFloat, at::kCPU);
  }
};

Models& models() {
  static Models m;
  return m;
}

Depth2ImgRequest request_of(const CaseFile& c) {
  Depth2ImgRequest r;
  r.prompt = "a photo of a cat";  // the README's prompt; the ids are checked below
  read_depth2img_case(c, r);
  return r;
}

void check_case(const std::string& file) {
  torch::NoGradGuard no_grad;
  const fs::path dir = test::reference_dir() / "pipeline_depth2img";
  CaseFile c((dir / file).string());
  auto& m = models();
  EXPECT_EQ(m.tok.tokenize_padded("a photo of a cat", TokenizerMode::HfSd2), c.file().get("input_ids_cond").to_i64());
  EXPECT_EQ(m.tok.tokenize_padded("", TokenizerMode::HfSd2), c.file().get("input_ids_uncond").to_i64());
  auto sched = make_scheduler(SchedulerConfig::load((dir / "scheduler").string()));
  const auto res = run_depth2img({m.unet.get(), m.vae.get(), m.te.get(), &m.tok}, *sched, request_of(c), true);
  EXPECT_EQ(res.timesteps, c.file().get("timesteps").to_i64());
  for (const char* name : {"latents", "decoded", "image_out"})
    EXPECT_LE(max_abs_diff(name == std::string("latents") ? res.latents
                           : name == std::string("decoded") ? res.decoded
                                                            : res.image_out,
                           c.tensor(name)),
              c.atol(name))
        << file << " " << name;
  for (const auto& [name, t] : res.intermediates) {
    const std::string key = "intermediate." + name;
    ASSERT_TRUE(c.has(key)) << key;
    EXPECT_LE(max_abs_diff(t, c.tensor(key)), c.atol(key)) << file << " " << key;
  }
  EXPECT_EQ(res.intermediates.size(), 10u);
}

TEST(Depth2Img, Strength1Fixture) { check_case("case_strength1.safetensors"); }
TEST(Depth2Img, Strength08Fixture) { check_case("case_strength0.8.safetensors"); }

TEST(Depth2Img, LoopHooksReplaceLatentsAndChooseTheUNet) {
  torch::NoGradGuard no_grad;
  auto& m = models();
  const fs::path dir = test::reference_dir() / "pipeline_depth2img";
  CaseFile c((dir / "case_strength0.8.safetensors").string());
  auto sched = make_scheduler(SchedulerConfig::load((dir / "scheduler").string()));
  sched->set_timesteps(3);
  const auto embeds = c.tensor("intermediate.prompt_embeds");
  const auto depth = c.tensor("intermediate.depth_mask");
  const auto start = c.tensor("noise");
  std::vector<std::int64_t> seen;
  SamplingHooks hooks;
  hooks.choose_unet = [&](std::int64_t, std::int64_t) { return UNetCall{m.unet.get(), depth}; };
  hooks.after_step = [&](std::int64_t i, std::int64_t t, const at::Tensor&, const at::Tensor&, const at::Tensor&) {
    seen.push_back(t);
  };
  const std::vector<std::int64_t> schedule = sched->timesteps();  // taken before the loop runs
  ASSERT_EQ(schedule.size(), 3u);
  const auto plain = run_guided_loop(*sched, schedule, start, embeds, 7.5, hooks);
  // after_step ran once per step, in the schedule's (descending) order.
  EXPECT_EQ(seen, schedule);
  EXPECT_TRUE(seen.size() == 3 && seen[0] > seen[1] && seen[1] > seen[2]);
  // A hook that replaces the latents before each call changes the result (blending works).
  sched->set_timesteps(3);
  hooks.before_unet = [&](std::int64_t, std::int64_t, const at::Tensor& lat) { return lat * 0; };
  const auto zeroed = run_guided_loop(*sched, sched->timesteps(), start, embeds, 7.5, hooks);
  EXPECT_GT(max_abs_diff(plain, zeroed), 1e-3);
  // The inpainting UNet with depth conditioning has the wrong channel count: an Error.
  sched->set_timesteps(3);
  hooks.choose_unet = [&](std::int64_t, std::int64_t) { return UNetCall{m.inpaint.get(), depth}; };
  EXPECT_THROW(run_guided_loop(*sched, sched->timesteps(), start, embeds, 7.5, hooks), Error);
  // depth2img refuses a UNet that is not a depth UNet.
  Depth2ImgRequest r = request_of(c);
  EXPECT_THROW(run_depth2img({m.inpaint.get(), m.vae.get(), m.te.get(), &m.tok}, *sched, r), Error);
}

}  // namespace
}  // namespace texture::diffusion
