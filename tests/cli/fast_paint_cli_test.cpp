// `texture paint --fast` and `texture edit --fast` (issue 23) through the binary with tiny
// random-weight models: the preset
// (DeepCache every 3 steps, DPM-Solver++ 15 steps, the tiny VAE given with --tiny-vae) is
// recorded in run.json, so `--resume RUN` alone keeps it; it is on the report page; another
// tiny VAE on resume is a one-line error; without a tiny VAE --fast says so and uses the full
// VAE. make-tiny-model --kind taesd writes the folder.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "cli/paint_cli_fixtures.h"

namespace texture {
namespace {
namespace fs = std::filesystem;
using json = nlohmann::json;
using test::nonempty_lines;
using test::shell_quote;

std::string q(const fs::path& p) { return shell_quote(p.string()); }
json read_json(const fs::path& p) { return json::parse(test::read_text(p)); }

TEST(FastPaintCli, FastIsRecordedResumedAndReported) {
  const fs::path dir = test::temp_dir("fast_paint_cli");
  const fs::path mesh = dir / "vase.obj", run = dir / "run", taesd = dir / "taesd", other = dir / "taesd-other";
  fs::copy_file(test::source_dir() / "examples" / "vase.obj", mesh);
  const auto made = test::run_cli("make-tiny-model --kind taesd " + q(taesd));
  ASSERT_EQ(made.exit_code, 0) << made.err;
  EXPECT_TRUE(fs::is_regular_file(taesd / "config.json"));
  EXPECT_TRUE(fs::is_regular_file(taesd / "diffusion_pytorch_model.safetensors"));
  ASSERT_EQ(test::run_cli("make-tiny-model --kind taesd --seed 4 " + q(other)).exit_code, 0);

  const std::string first = "paint " + q(mesh) + " --prompt 'a glazed vase' -o " + q(run) + " --config " +
                            q(test::fast_paint_config(dir)) + " --views '0,60,1.5;180,60,1.5'" +
                            test::tiny_model_args() + " --turntable-frames 0 --fast --tiny-vae " + q(taesd);
  const auto r1 = test::run_cli(first + " --stop-after 1", 600);
  ASSERT_EQ(r1.exit_code, 0) << r1.err;
  EXPECT_NE(r1.err.find("tiny VAE"), std::string::npos) << r1.err;
  EXPECT_NE(r1.err.find("DeepCache"), std::string::npos) << r1.err;

  const json m = read_json(run / "run.json");
  EXPECT_EQ(m["config"]["diffusion"]["cache_interval"], 3);
  EXPECT_EQ(m["config"]["diffusion"]["vae"], "tiny");
  EXPECT_EQ(m["config"]["guide"]["scheduler"], "dpmsolver++");
  EXPECT_EQ(m["config"]["guide"]["num_inference_steps"], 15);
  EXPECT_EQ(m["tiny_vae"]["folder"], fs::weakly_canonical(taesd).string());

  // Another tiny VAE on resume: one line, nothing painted.
  const auto wrong = test::run_cli("paint --resume " + q(run) + " --tiny-vae " + q(other));
  EXPECT_EQ(wrong.exit_code, 1);
  EXPECT_EQ(nonempty_lines(wrong.err), 1) << wrong.err;
  EXPECT_NE(wrong.err.find("tiny-vae"), std::string::npos) << wrong.err;

  // --resume alone continues with the recorded preset and tiny VAE.
  const auto resumed = test::run_cli("paint --resume " + q(run), 600);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_NE(resumed.err.find("tiny VAE"), std::string::npos) << resumed.err;
  EXPECT_TRUE(fs::is_regular_file(run / "texture.png"));
  const std::string page = test::read_text(run / "report.html");
  EXPECT_NE(page.find("DeepCache: a full UNet pass every 3 steps"), std::string::npos);
  EXPECT_NE(page.find("tiny VAE (TAESD)"), std::string::npos);
  const json summary = read_json(run / "summary.json");
  EXPECT_GT(summary["diffusion_parts"].value("unet_cached", 0.0), 0.0) << summary.dump();

  // `texture edit --fast` of the painted run: the same preset, recorded, and resumed from it.
  const fs::path edit = dir / "edit";
  const auto e1 = test::run_cli("edit " + q(run / "mesh.obj") + " --texture " + q(run / "texture.png") +
                                    " --prompt 'a cracked vase' -o " + q(edit) + " --fast --tiny-vae " + q(taesd) +
                                    " --stop-after 1",
                                600);
  ASSERT_EQ(e1.exit_code, 0) << e1.err;
  EXPECT_NE(e1.err.find("DeepCache"), std::string::npos) << e1.err;
  const json em = read_json(edit / "run.json");
  EXPECT_EQ(em["command"], "edit");
  EXPECT_EQ(em["config"]["diffusion"]["cache_interval"], 3);
  EXPECT_EQ(em["config"]["diffusion"]["vae"], "tiny");
  EXPECT_EQ(em["config"]["guide"]["num_inference_steps"], 15);
  const auto e2 = test::run_cli("edit --resume " + q(edit), 600);
  ASSERT_EQ(e2.exit_code, 0) << e2.err;
  EXPECT_TRUE(fs::is_regular_file(edit / "texture.png"));
  EXPECT_NE(test::read_text(edit / "report.html").find("DeepCache: a full UNet pass every 3 steps"),
            std::string::npos);
}

TEST(FastPaintCli, WithoutATinyVaeItSaysSoAndUsesTheFullOne) {
  const fs::path dir = test::temp_dir("fast_paint_cli_full_vae");
  const fs::path mesh = dir / "vase.obj", run = dir / "run", cache = dir / "empty-hf-cache";
  fs::copy_file(test::source_dir() / "examples" / "vase.obj", mesh);
  fs::create_directories(cache);
  ::setenv("HF_HUB_CACHE", cache.c_str(), 1);  // inherited by the binary: no madebyollin/taesd there
  const auto r = test::run_cli("paint " + q(mesh) + " --prompt 'a vase' -o " + q(run) + " --config " +
                                   q(test::fast_paint_config(dir)) + " --views '0,60,1.5'" + test::tiny_model_args() +
                                   " --turntable-frames 0 --fast",
                               600);
  ::unsetenv("HF_HUB_CACHE");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("note: --fast: no tiny autoencoder"), std::string::npos) << r.err;
  const json m = read_json(run / "run.json");
  EXPECT_EQ(m["config"]["diffusion"]["vae"], "full");
  EXPECT_EQ(m["config"]["diffusion"]["cache_interval"], 3);
  EXPECT_FALSE(m.contains("tiny_vae"));
  // A --tiny-vae that is not there is an error, not a silent fallback.
  const auto missing = test::run_cli("paint " + q(mesh) + " --prompt 'a vase' -o " + q(dir / "run2") +
                                     test::tiny_model_args() + " --fast --tiny-vae " + q(dir / "nope"));
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_EQ(nonempty_lines(missing.err), 1) << missing.err;
}

}  // namespace
}  // namespace texture
