// <texture/texture.h>'s painting (texture::texture, issue 26): api::paint makes the run
// `texture paint` makes, texture for texture; its progress callback sees every step; its stop
// callback leaves a run that api::resume_paint and `texture paint --resume` both finish.
#include <texture/texture.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>
#include <string>

#include "cli/paint_cli_fixtures.h"
#include "support/test_support.h"

namespace texture {
namespace {

namespace fs = std::filesystem;
using test::shell_quote;

std::string q(const fs::path& p) { return shell_quote(p.string()); }

api::PaintSettings settings_of(const fs::path& dir) {
  api::PaintSettings s;
  s.prompt = "a glazed vase";
  s.seed = 3;
  s.views = {api::View{0.f, 60.f, 1.5f}, api::View{180.f, 60.f, 1.5f}};
  s.config_file = test::fast_paint_config(dir).string();
  s.depth_model = (test::cli_tiny_models_dir() / "depth").string();
  s.inpaint_model = (test::cli_tiny_models_dir() / "inpaint").string();
  return s;
}

TEST(LibraryPaint, PaintsWhatTexturePaintPaintsWithProgressStopAndResume) {
  const fs::path dir = test::temp_dir("library_paint");
  const fs::path mesh = dir / "vase.obj";
  fs::copy_file(test::source_dir() / "examples" / "vase.obj", mesh);
  const auto cli = test::run_cli(
      "paint " + q(mesh) + " --prompt 'a glazed vase' --seed 3 --views '0,60,1.5;180,60,1.5'" + " --config " +
          q(test::fast_paint_config(dir)) + test::tiny_model_args() + " -q -o " + q(dir / "cli"),
      600);
  ASSERT_EQ(cli.exit_code, 0) << cli.err;
  const std::string expected = test::read_text(dir / "cli" / "texture.png");

  // Stopped before the second view: one view painted, every step of it reported.
  api::PaintSettings s = settings_of(dir);
  int steps_seen = 0, asked = 0;
  api::PaintProgress last;
  s.on_progress = [&](const api::PaintProgress& p) { ++steps_seen, last = p; };
  s.should_stop = [&] { return ++asked > 1; };
  const api::PaintResult stopped = api::paint(mesh.string(), (dir / "api").string(), s);
  EXPECT_FALSE(stopped.complete);
  EXPECT_EQ(stopped.views_painted, 1);
  EXPECT_TRUE(stopped.texture_png.empty());
  EXPECT_EQ(last.view, 0);
  EXPECT_EQ(last.views, 2);
  EXPECT_GE(steps_seen, 20) << "the fast config samples 20 steps";
  EXPECT_EQ(last.step, last.steps);
  EXPECT_TRUE(fs::is_regular_file(dir / "api" / "run.json"));

  // ... resumed by the library: the CLI's texture, byte for byte.
  const api::PaintResult done = api::resume_paint((dir / "api").string());
  ASSERT_TRUE(done.complete);
  EXPECT_EQ(done.views_painted, 1);
  EXPECT_EQ(test::read_text(done.texture_png), expected);
  EXPECT_TRUE(fs::is_regular_file(done.mesh_glb));

  // ... or by `texture paint --resume`, from the run.json the library wrote.
  s.should_stop = [calls = 0]() mutable { return ++calls > 1; };
  s.on_progress = nullptr;
  ASSERT_FALSE(api::paint(mesh.string(), (dir / "api2").string(), s).complete);
  const auto resumed = test::run_cli("paint --resume " + q(dir / "api2") + " -q", 600);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(test::read_text(dir / "api2" / "texture.png"), expected);

  // A folder that holds a run is refused, and so is an empty prompt.
  EXPECT_THROW(api::paint(mesh.string(), (dir / "api").string(), settings_of(dir)), std::runtime_error);
  api::PaintSettings no_prompt = settings_of(dir);
  no_prompt.prompt.clear();
  EXPECT_THROW(api::paint(mesh.string(), (dir / "api3").string(), no_prompt), std::runtime_error);
  EXPECT_THROW(api::resume_paint((dir / "nothing").string()), std::runtime_error);
}

}  // namespace
}  // namespace texture
