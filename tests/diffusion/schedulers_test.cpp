// Schedulers against tests/fixtures/reference/schedulers: the float32 beta schedule, add_noise,
// DDIM / PNDM / DPM-Solver++ rollouts (whole sequences, since PNDM and DPM keep a history),
// DPM's sigmas, and the two JSON tables (timestep spacings, img2img start timesteps).
#include "nn/diffusion/schedulers.h"

#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/file_util.h"
#include "nn/tools/case_file.h"
#include "support/test_support.h"

namespace texture::diffusion {
namespace {

namespace fs = std::filesystem;
using Ids = std::vector<std::int64_t>;

fs::path sched_dir() { return test::reference_dir() / "schedulers"; }
// The SD2 repositories' scheduler_config.json has no timestep_spacing key (each class then
// uses its own default); the fixture folders hold configs with every default filled in.
SchedulerConfig sd2_config() {
  auto c = SchedulerConfig::load((test::reference_dir() / "schedulers/pndm").string());
  c.timestep_spacing.clear();
  return c;
}

TEST(Schedulers, AlphasCumprodMatchBitForBit) {
  CaseFile c((sched_dir() / "alphas_cumprod.safetensors").string());
  auto s = make_scheduler(sd2_config().with_class("ddim"));
  EXPECT_TRUE(s->betas().equal(c.tensor("betas")));
  EXPECT_TRUE(s->alphas_cumprod().equal(c.tensor("alphas_cumprod")));
  EXPECT_TRUE(s->final_alpha_cumprod().reshape({1}).equal(c.tensor("final_alpha_cumprod")));
}

TEST(Schedulers, AddNoise) {
  CaseFile c((sched_dir() / "case_add_noise.safetensors").string());
  for (const char* cls : {"ddim", "pndm", "dpmsolver++"}) {
    auto s = make_scheduler(sd2_config().with_class(cls));
    const auto out = s->add_noise(c.tensor("original_samples"), c.tensor("noise"), c.tensor("timesteps"));
    EXPECT_LE(max_abs_diff(out, c.tensor("noisy_samples")), c.atol("noisy_samples")) << cls;
  }
}

void check_rollout(const std::string& folder, int steps) {
  const auto cfg = SchedulerConfig::load((sched_dir() / folder).string());
  CaseFile c((sched_dir() / folder / ("case_steps" + std::to_string(steps) + ".safetensors")).string());
  auto s = make_scheduler(cfg);
  s->set_timesteps(steps);
  ASSERT_EQ(s->timesteps(), c.file().get("timesteps").to_i64());
  if (c.has("sigmas")) EXPECT_LE(max_abs_diff(scheduler_sigmas(*s), c.tensor("sigmas")), 1e-6);
  const auto outputs = c.tensor("model_outputs");
  const auto expected = c.tensor("prev_samples");
  auto sample = c.tensor("sample_0");
  std::vector<at::Tensor> got;
  for (std::size_t i = 0; i < s->timesteps().size(); ++i) {
    sample = s->step(outputs[static_cast<std::int64_t>(i)], s->timesteps()[i], sample);
    got.push_back(sample);
  }
  EXPECT_LE(max_abs_diff(at::stack(got), expected), c.atol("prev_samples")) << folder << " " << steps;
}

TEST(Schedulers, DDIMRollouts) {
  for (int n : {10, 20, 50}) check_rollout("ddim", n);
}
TEST(Schedulers, PNDMRollouts) {
  for (int n : {10, 20, 50}) check_rollout("pndm", n);
}
TEST(Schedulers, DPMSolverRollouts) {
  for (int n : {10, 20, 50}) check_rollout("dpmsolver_multistep", n);
}

const char* class_key(const std::string& key) {
  return key == "ddim" ? "ddim" : key == "pndm" ? "pndm" : "dpmsolver++";
}

TEST(Schedulers, TimestepSpacingTable) {
  const auto j = nlohmann::json::parse(read_file_text(sched_dir() / "timestep_spacing.json"));
  int checked = 0;
  for (const auto& [cls, by_n] : j["default"].items()) {
    auto s = make_scheduler(sd2_config().with_class(class_key(cls)));
    for (const auto& [n, ts] : by_n.items()) {
      s->set_timesteps(std::stoi(n));
      EXPECT_EQ(s->timesteps(), ts.get<Ids>()) << cls << " default " << n;
      ++checked;
    }
  }
  for (const auto& [cls, by_spacing] : j["overridden"].items()) {
    for (const auto& [spacing, by_n] : by_spacing.items()) {
      auto cfg = sd2_config().with_class(class_key(cls));
      cfg.timestep_spacing = spacing;
      auto s = make_scheduler(cfg);
      for (const auto& [n, ts] : by_n.items()) {
        s->set_timesteps(std::stoi(n));
        EXPECT_EQ(s->timesteps(), ts.get<Ids>()) << cls << " " << spacing << " " << n;
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 3 * 3 + 3 * 3 * 3);
}

TEST(Schedulers, Img2ImgTimestepsTable) {
  const auto j = nlohmann::json::parse(read_file_text(sched_dir() / "img2img_timesteps.json"));
  int checked = 0;
  for (const auto& [cls, entries] : j["entries"].items()) {
    auto s = make_scheduler(sd2_config().with_class(class_key(cls)));
    for (const auto& e : entries) {
      s->set_timesteps(e["num_inference_steps"].get<int>());
      const auto r = img2img_timesteps(*s, e["strength"].get<double>());
      EXPECT_EQ(r.init_timestep, e["init_timestep"].get<std::int64_t>());
      EXPECT_EQ(r.t_start, e["t_start"].get<std::int64_t>());
      EXPECT_EQ(r.timesteps, e["timesteps"].get<Ids>()) << cls;
      EXPECT_EQ(r.timesteps.front(), e["latent_timestep"].get<std::int64_t>());
      // The same from the float a MethodConfig holds.
      const auto rf = img2img_timesteps(*s, strength_from_float(e["strength"].get<float>()));
      EXPECT_EQ(rf.timesteps, r.timesteps);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 3 * 3 * 5);
  EXPECT_EQ(strength_from_float(0.7f) * 10, 7.0);  // int(10 * 0.7f) would be 6
}

TEST(Schedulers, BadConfigsAreErrors) {
  const fs::path dir = test::temp_dir("sched_bad");
  auto write = [&](const std::string& text) {
    write_text_atomically(dir / "scheduler_config.json", text);
    return dir.string();
  };
  EXPECT_THROW(SchedulerConfig::load(write("{\"_class_name\": \"EulerDiscreteScheduler\"}")), Error);
  EXPECT_THROW(SchedulerConfig::load(write("{\"beta_start\": 0.1}")), Error);  // no class
  EXPECT_THROW(SchedulerConfig::load(write("{\"_class_name\": \"DDIMScheduler\", \"clip_sample\": true}")), Error);
  EXPECT_THROW(SchedulerConfig::load(write("{\"_class_name\": \"DDIMScheduler\", \"beta_schedule\": \"squaredcos_cap_v2\"}")),
               Error);
  EXPECT_THROW(SchedulerConfig::load(write("[1]")), Error);
  EXPECT_THROW(SchedulerConfig::load(write("{not json")), Error);
  EXPECT_THROW(SchedulerConfig::load(test::temp_dir("sched_empty").string()), Error);
  EXPECT_THROW(sd2_config().with_class("euler"), Error);
  auto s = make_scheduler(sd2_config());
  EXPECT_THROW(s->set_timesteps(0), Error);
  EXPECT_THROW(s->set_timesteps(1001), Error);
}

}  // namespace
}  // namespace texture::diffusion
