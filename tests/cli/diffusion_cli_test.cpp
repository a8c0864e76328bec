// The runners get --threads 1: the suite shares 2 cores with the build, where OpenMP threads
// spinning against a loaded machine run several times slower than one thread.
// The diffusion commands through the built `texture` binary: tokenize, debug inspect, and
// the fixture runners (text-encoder, scheduler, depth2img, img2img-step) compared with the
// reference outputs; bad input exits 1 with one line.
#include <gtest/gtest.h>

#include "core/file_util.h"
#include "io/safetensors.h"
#include "support/test_support.h"

namespace texture {
namespace {

namespace fs = std::filesystem;
using test::shell_quote;

std::string fixture(const std::string& p) { return (test::reference_dir() / p).string(); }

double max_diff(const TensorView& a, const TensorView& b) {
  if (a.shape != b.shape) return 1e30;
  const auto x = a.to_f64(), y = b.to_f64();
  double m = 0;
  for (std::size_t i = 0; i < x.size(); ++i) m = std::max(m, std::abs(x[i] - y[i]));
  return m;
}

double atol(const SafetensorsFile& c, const std::string& name) {
  const auto it = c.metadata().find("atol." + name);
  return it == c.metadata().end() ? 0.0 : std::stod(it->second);
}

// Every name in `names` is in the output and within the case's tolerance.
void compare(const std::string& out_path, const std::string& case_path, const std::vector<std::string>& names) {
  const auto out = SafetensorsFile::open(out_path);
  const auto c = SafetensorsFile::open(case_path);
  for (const auto& n : names) {
    ASSERT_NE(out->find(n), nullptr) << n;
    EXPECT_LE(max_diff(out->get(n), c->get(n)), atol(*c, n)) << n;
  }
}

TEST(DiffusionCli, TokenizePrintsThe77Ids) {
  const auto r = test::run_cli("tokenize --json --vocab " + shell_quote(fixture("tokenizer/bpe_simple_vocab_16e6.txt.gz")) +
                               " 'a photo of a cat'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::string expected = "[49406, 320, 1125, 539, 320, 2368, 49407";
  for (int i = 7; i < 77; ++i) expected += ", 0";
  EXPECT_EQ(r.out, expected + "]\n");
  const auto sd1 = test::run_cli("tokenize --pad sd1 --vocab " + shell_quote(fixture("tokenizer/bpe_simple_vocab_16e6.txt.gz")) + " '! !! !!!'");
  ASSERT_EQ(sd1.exit_code, 0) << sd1.err;
  EXPECT_EQ(sd1.out.rfind("49406 256 748 995 49407 49407 ", 0), 0u) << sd1.out;
  const auto bad = test::run_cli("tokenize --vocab /nonexistent.gz hello");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("/nonexistent.gz"), std::string::npos);
}

TEST(DiffusionCli, InspectListsTensorsOrFailsCleanly) {
  const auto r = test::run_cli("debug inspect " + shell_quote(fixture("vae/case_decode_nonsquare.safetensors")));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("latent\tF32\t[1, 4, 12, 20]"), std::string::npos) << r.out;
  const fs::path bad = test::temp_dir("cli_inspect") / "bad.safetensors";
  write_text_atomically(bad, std::string("\x10\x00\x00\x00\x00\x00\x00\x00{\"a\": 1}", 17));
  const auto e = test::run_cli("debug inspect " + shell_quote(bad.string()));
  EXPECT_EQ(e.exit_code, 1);
  EXPECT_FALSE(e.signaled);
  EXPECT_NE(e.err.find(bad.string()), std::string::npos) << e.err;
}

TEST(DiffusionCli, SchedulerAndTextEncoderRunners) {
  const fs::path dir = test::temp_dir("cli_sched");
  for (const char* folder : {"ddim", "pndm", "dpmsolver_multistep"}) {
    const std::string out = (dir / (std::string(folder) + ".safetensors")).string();
    const std::string c = fixture(std::string("schedulers/") + folder + "/case_steps10.safetensors");
    const auto r = test::run_cli("debug run scheduler --model " + shell_quote(fixture(std::string("schedulers/") + folder)) +
                                 " --case " + shell_quote(c) + " -o " + shell_quote(out));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    compare(out, c, {"prev_samples", "timesteps"});
  }
  const std::string out = (dir / "add_noise.safetensors").string();
  ASSERT_EQ(test::run_cli("debug run scheduler --model " + shell_quote(fixture("schedulers/ddim")) + " --case " +
                          shell_quote(fixture("schedulers/case_add_noise.safetensors")) + " -o " + shell_quote(out))
                .exit_code,
            0);
  compare(out, fixture("schedulers/case_add_noise.safetensors"), {"noisy_samples"});

  const std::string te = (dir / "te.safetensors").string();
  const std::string c = fixture("clip_text_gelu/case_random_ids.safetensors");
  const auto r = test::run_cli("debug run text-encoder --model " + shell_quote(fixture("clip_text_gelu")) + " --case " +
                               shell_quote(c) + " -o " + shell_quote(te));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  compare(te, c, {"last_hidden_state", "hidden_states.0", "hidden_states.1", "hidden_states.2", "pooler_output"});
  // A UNet folder given as a text encoder: one line, exit 1.
  const auto bad = test::run_cli("debug run text-encoder --model " + shell_quote(fixture("unet_depth")) + " --case " +
                                 shell_quote(c) + " -o " + shell_quote(te));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_EQ(bad.err.rfind("error: ", 0), 0u) << bad.err;
  EXPECT_NE(bad.err.find("unet_depth"), std::string::npos) << bad.err;  // names the folder
  EXPECT_EQ(bad.err.find('\n'), bad.err.size() - 1) << bad.err;
}

TEST(DiffusionCli, Depth2ImgRunner) {
  const fs::path dir = test::temp_dir("cli_d2i");
  const std::string out = (dir / "out.safetensors").string();
  const std::string c = fixture("pipeline_depth2img/case_strength0.8.safetensors");
  const auto r = test::run_cli("debug run depth2img --unet " + shell_quote(fixture("unet_depth")) + " --vae " +
                               shell_quote(fixture("vae")) + " --text-encoder " +
                               shell_quote(fixture("pipeline_depth2img/text_encoder")) + " --tokenizer " +
                               shell_quote(fixture("tokenizer/bpe_simple_vocab_16e6.txt.gz")) + " --scheduler " +
                               shell_quote(fixture("pipeline_depth2img/scheduler")) + " --case " + shell_quote(c) + " -o " +
                               shell_quote(out) + " --threads 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  compare(out, c, {"latents", "decoded", "image_out", "timesteps", "intermediate.prompt_embeds",
                   "intermediate.step_latents"});
}

TEST(DiffusionCli, Img2ImgStepRunnerLaterView) {
  const fs::path dir = test::temp_dir("cli_i2i");
  const std::string out = (dir / "out.safetensors").string();
  const std::string c = fixture("texture/img2img/case_later_view.safetensors");
  const auto r = test::run_cli("debug run img2img-step --unet " + shell_quote(fixture("unet_depth")) + " --inpaint-unet " +
                               shell_quote(fixture("unet_inpaint")) + " --vae " + shell_quote(fixture("vae")) + " --case " +
                               shell_quote(c) + " -o " + shell_quote(out) + " --threads 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  compare(out, c, {"latents", "target_rgb", "trace.timesteps", "trace.unet", "trace.blend", "trace.mask",
                   "intermediate.update_mask_latent", "intermediate.check_mask_latent", "intermediate.masked_latents",
                   "intermediate.step_latents_sel", "intermediate.step_latents_absmean_absmax", "intermediate.decoded"});
  // Without the inpainting UNet this case cannot run: a clear error.
  const auto bad = test::run_cli("debug run img2img-step --unet " + shell_quote(fixture("unet_depth")) + " --vae " +
                                 shell_quote(fixture("vae")) + " --case " + shell_quote(c) + " -o " + shell_quote(out));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("--inpaint-unet"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace texture
