// <texture/texture.h>'s editing and learning (texture::texture, issue 26): api::edit refines a
// texture as `texture edit` does, texture for texture, through a stop and resume_edit; a
// scribble equal to the texture is nothing to edit; api::learn learns the concept `texture learn`
// learns, weights for weights, through a stop and a resume, with a callback per step.
#include <texture/texture.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "cli/paint_cli_fixtures.h"
#include "support/test_support.h"

namespace texture {
namespace {

namespace fs = std::filesystem;
using test::shell_quote;

std::string q(const fs::path& p) { return shell_quote(p.string()); }

// A smooth 64-texel atlas (the vase's UVs take any square texture).
api::Image gradient_atlas() {
  api::Image image;
  image.width = image.height = 64;
  image.channels = 3;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      image.pixels.push_back(x / 63.f);
      image.pixels.push_back(y / 63.f);
      image.pixels.push_back(0.5f);
    }
  return image;
}

TEST(LibraryEdit, RefinesWhatTextureEditRefinesWithStopAndResume) {
  const fs::path dir = test::temp_dir("library_edit");
  const fs::path mesh = dir / "vase.obj";
  fs::copy_file(test::source_dir() / "examples" / "vase.obj", mesh);
  const fs::path atlas = dir / "atlas.png";
  gradient_atlas().save_png(atlas.string());
  const auto cli =
      test::run_cli("edit " + q(mesh) + " --texture " + q(atlas) +
                        " --prompt 'a glazed vase' --seed 5 --views '0,60,1.5;180,60,1.5' --config " +
                        q(test::fast_paint_config(dir)) + test::tiny_model_args() + " -q -o " + q(dir / "cli"),
                    600);
  ASSERT_EQ(cli.exit_code, 0) << cli.err;
  const std::string expected = test::read_text(dir / "cli" / "texture.png");

  api::EditSettings s;
  s.texture = atlas.string();
  s.prompt = "a glazed vase";
  s.seed = 5;
  s.views = {api::View{0.f, 60.f, 1.5f}, api::View{180.f, 60.f, 1.5f}};
  s.config_file = test::fast_paint_config(dir).string();
  s.depth_model = (test::cli_tiny_models_dir() / "depth").string();
  s.inpaint_model = (test::cli_tiny_models_dir() / "inpaint").string();
  int steps_seen = 0;
  s.on_progress = [&](const api::PaintProgress&) { ++steps_seen; };
  s.should_stop = [asked = 0]() mutable { return ++asked > 1; };
  const api::EditResult stopped = api::edit(mesh.string(), (dir / "api").string(), s);
  EXPECT_FALSE(stopped.complete);
  EXPECT_EQ(stopped.views_painted, 1);
  EXPECT_GT(steps_seen, 0);
  EXPECT_TRUE(fs::is_regular_file(dir / "api" / "run.json"));
  EXPECT_THROW(api::resume_paint((dir / "api").string()), std::runtime_error) << "an edit run is not a paint run";

  const api::EditResult done = api::resume_edit((dir / "api").string());
  ASSERT_TRUE(done.complete);
  EXPECT_EQ(done.views_painted, 1);
  EXPECT_EQ(test::read_text(done.texture_png), expected);
  // ... and `texture edit --resume` continues the library's runs too.
  ASSERT_FALSE(api::edit(mesh.string(), (dir / "api2").string(), s).complete);
  const auto resumed = test::run_cli("edit --resume " + q(dir / "api2") + " -q", 600);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(test::read_text(dir / "api2" / "texture.png"), expected);

  // A scribble that equals the texture: nothing to edit, no run folder.
  api::EditSettings same = s;
  same.should_stop = nullptr;
  same.scribble = atlas.string();
  const api::EditResult nothing = api::edit(mesh.string(), (dir / "same").string(), same);
  EXPECT_TRUE(nothing.nothing_to_edit);
  EXPECT_FALSE(nothing.complete);
  EXPECT_FALSE(fs::exists(dir / "same" / "run.json"));

  // A scribble: the texels it changed are counted.
  api::Image scribbled = gradient_atlas();
  for (int y = 20; y < 44; ++y)
    for (int x = 20; x < 44; ++x)
      for (int c = 0; c < 3; ++c) scribbled.pixels[(y * 64 + x) * 3 + c] = c == 0 ? 1.f : 0.f;
  scribbled.save_png((dir / "scribble.png").string());
  api::EditSettings scribble = same;
  scribble.scribble = (dir / "scribble.png").string();
  const api::EditResult edited = api::edit(mesh.string(), (dir / "scribbled").string(), scribble);
  ASSERT_TRUE(edited.complete);
  EXPECT_EQ(edited.edited_texels, 24u * 24u);
  EXPECT_LE(edited.unrefined_texels, edited.edited_texels);

  api::EditSettings no_texture = s;
  no_texture.texture.clear();
  EXPECT_THROW(api::edit(mesh.string(), (dir / "none").string(), no_texture), std::runtime_error);
}

TEST(LibraryLearn, LearnsWhatTextureLearnLearnsWithStopAndResume) {
  const fs::path dir = test::temp_dir("library_learn");
  api::Mesh vase = api::Mesh::load((test::source_dir() / "examples" / "vase.obj").string());
  const api::Image texture = gradient_atlas();
  vase.save((dir / "source.obj").string(), &texture);
  const fs::path config = dir / "learn.json";  // 64 px training images rendered at 96 px
  std::ofstream(config) << R"({"transfer": {"dataset_image_size": 64, "dataset_render_size": 96}})"
                        << "\n";
  const std::string depth = (test::cli_tiny_models_dir() / "depth").string();
  const auto cli = test::run_cli("learn " + q(dir / "source.obj") + " -o " + q(dir / "cli") + " --depth-model " +
                                     shell_quote(depth) + " --images-per-direction 1 --seed 3 --steps 2 --config " +
                                     q(config) + " -q",
                                 300);
  ASSERT_EQ(cli.exit_code, 0) << cli.err;

  api::LearnSettings s;
  s.depth_model = depth;
  s.steps = 2;
  s.images_per_direction = 1;
  s.seed = 3;
  s.config_file = config.string();
  std::vector<api::LearnProgress> seen;
  s.on_progress = [&](const api::LearnProgress& p) { seen.push_back(p); };
  s.should_stop = [asked = 0]() mutable { return ++asked > 1; };
  const api::LearnResult stopped = api::learn((dir / "source.obj").string(), (dir / "api").string(), s);
  EXPECT_FALSE(stopped.complete);
  EXPECT_EQ(stopped.steps_done, 1);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0].step, 1);
  EXPECT_EQ(seen[0].steps, 2);
  EXPECT_EQ(seen[0].loss, stopped.losses.at(0));

  s.resume = true;
  s.should_stop = nullptr;
  const api::LearnResult done = api::learn((dir / "source.obj").string(), (dir / "api").string(), s);
  ASSERT_TRUE(done.complete);
  EXPECT_EQ(done.steps_done, 2);
  EXPECT_EQ(done.losses.size(), 1u);
  EXPECT_EQ(seen.size(), 2u);
  EXPECT_EQ(done.concept_dir, fs::weakly_canonical(fs::absolute(dir / "api")).string());
  // Resumed or not, the same training: the concept's tokens and UNet byte for byte.
  for (const char* f : {"learned_embeds.safetensors", "unet/diffusion_pytorch_model.safetensors"})
    EXPECT_EQ(test::read_text(dir / "api" / f), test::read_text(dir / "cli" / f)) << f;
  EXPECT_TRUE(fs::is_regular_file(dir / "api" / "report.html"));

  api::LearnSettings fresh = s;  // a new concept, so that the missing mesh is what fails
  fresh.resume = false;
  EXPECT_THROW(api::learn((dir / "missing.obj").string(), (dir / "api3").string(), fresh), std::runtime_error);
}

}  // namespace
}  // namespace texture
