// `texture learn` and `texture paint --concept` through the binary, with tiny random models:
// an untextured mesh is refused in one line; a textured sphere is learnt for a few steps into
// a concept folder, which then paints another mesh end to end.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "cli/paint_cli_fixtures.h"
#include "geometry/mesh.h"
#include "geometry/procedural_meshes.h"
#include "image/image.h"
#include "io/obj_export.h"

namespace texture {
namespace {
namespace fs = std::filesystem;
using test::shell_quote;
using test::uv_sphere;

Image checker_texture() {
  Image t(16, 16, 3);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) {
      const bool a = ((x / 4) + (y / 4)) % 2 == 0;
      t.at(x, y, 0) = a ? 0.9f : 0.1f;
      t.at(x, y, 1) = 0.3f;
      t.at(x, y, 2) = a ? 0.1f : 0.8f;
    }
  return t;
}

// 64 px training images rendered at 96 px: seconds, not minutes.
fs::path small_learn_config(const fs::path& dir) {
  const auto path = dir / "learn.json";
  std::ofstream(path) << R"({"transfer": {"dataset_image_size": 64, "dataset_render_size": 96}})" << "\n";
  return path;
}

std::string depth_model_arg() { return " --depth-model " + shell_quote((test::cli_tiny_models_dir() / "depth").string()); }

TEST(LearnCli, UntexturedMeshIsAOneLineError) {
  const auto dir = test::temp_dir("learn_cli_untextured");
  save_obj((dir / "plain.obj").string(), uv_sphere(6, 12), nullptr);
  const auto r = test::run_cli("learn " + shell_quote((dir / "plain.obj").string()) + " -o " +
                               shell_quote((dir / "c").string()) + depth_model_arg() + " --steps 1");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("plain.obj: has no texture"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;  // one line
  EXPECT_FALSE(fs::exists(dir / "c"));
}

// --optimizer adamw: the reference's torch AdamW, its state in optimizer.pt; an unknown one is refused.
TEST(LearnCli, OptimizerFlag) {
  const auto dir = test::temp_dir("learn_cli_optimizer");
  const Image texture = checker_texture();
  save_obj((dir / "source.obj").string(), uv_sphere(8, 16), &texture);
  const std::string learn = "learn " + shell_quote((dir / "source.obj").string()) + depth_model_arg() +
                            " --images-per-direction 1 --steps 1 -q --config " +
                            shell_quote(small_learn_config(dir).string());
  const auto r = test::run_cli(learn + " -o " + shell_quote((dir / "c").string()) + " --optimizer adamw", 300);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::is_regular_file(dir / "c" / "training" / "optimizer.pt"));
  EXPECT_FALSE(fs::exists(dir / "c" / "training" / "optimizer.safetensors"));
  EXPECT_EQ(nlohmann::json::parse(test::read_text(dir / "c" / "training" / "state.json"))["optimizer"], "adamw");
  const auto bad = test::run_cli(learn + " -o " + shell_quote((dir / "d").string()) + " --optimizer sgd");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("--optimizer"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "d"));
}

TEST(LearnCli, LearnsAConceptAndPaintsAnotherMeshWithIt) {
  const auto dir = test::temp_dir("learn_cli_concept");
  const Image texture = checker_texture();
  save_obj((dir / "source.obj").string(), uv_sphere(10, 20), &texture);
  const fs::path learned = dir / "concept";
  const std::string learn = "learn " + shell_quote((dir / "source.obj").string()) + " -o " + shell_quote(learned.string()) +
                            depth_model_arg() + " --images-per-direction 1 --seed 3 --checkpoint-every 2 --config " +
                            shell_quote(small_learn_config(dir).string()) + " -q";
  const auto r = test::run_cli(learn + " --steps 2", 300);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"concept.json", "learned_embeds.safetensors", "unet/config.json",
                        "unet/diffusion_pytorch_model.safetensors", "training/optimizer.safetensors",
                        "training/state.json"})
    EXPECT_TRUE(fs::is_regular_file(learned / f)) << f;
  // The CPU default: AdamW with 8-bit moments, recorded for --resume.
  EXPECT_EQ(nlohmann::json::parse(test::read_text(learned / "training" / "state.json"))["optimizer"], "adamw8bit");
  // --resume continues to the new total.
  const auto resumed = test::run_cli("learn " + shell_quote((dir / "source.obj").string()) + " -o " +
                                         shell_quote(learned.string()) + " --resume --steps 3 -q --config " +
                                         shell_quote(small_learn_config(dir).string()) + " --images-per-direction 1",
                                     300);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  const auto manifest = nlohmann::json::parse(test::read_text(learned / "concept.json"));
  EXPECT_EQ(manifest["format"], "texture.cpp-concept");
  EXPECT_EQ(manifest["training_steps"], 3);
  ASSERT_EQ(manifest["tokens"].size(), 7u);
  EXPECT_EQ(manifest["tokens"][6]["token"], "<S_texture>");

  save_obj((dir / "target.obj").string(), uv_sphere(8, 16), nullptr);
  const auto run = dir / "run";
  const auto paint = test::run_cli("paint " + shell_quote((dir / "target.obj").string()) + " -o " +
                                       shell_quote(run.string()) + test::tiny_model_args() + " --concept " +
                                       shell_quote(learned.string()) + " --prompt 'a <D_v> photo of a <S_texture>'" +
                                       " --config " + shell_quote(test::fast_paint_config(dir).string()) +
                                       " --views '0,60,1.4;180,60,1.4' --turntable-frames 0",
                                   600);
  ASSERT_EQ(paint.exit_code, 0) << paint.err;
  EXPECT_TRUE(fs::is_regular_file(run / "mesh.glb"));
  // The model summary names the concept folder and its 7 tokens.
  EXPECT_NE(paint.err.find(learned.string() + ": 7 tokens"), std::string::npos) << paint.err;

  // A folder that is not a concept: one line, exit 1.
  const auto bad = test::run_cli("paint " + shell_quote((dir / "target.obj").string()) + " -o " +
                                 shell_quote((dir / "run2").string()) + test::tiny_model_args() + " --concept " +
                                 shell_quote(dir.string()) + " --prompt 'a <D_v> photo'" + " --config " +
                                 shell_quote(test::fast_paint_config(dir).string()));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("concept.json"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace texture
