// The photo-network commands through the built binary: debug run depth-estimator / saliency on
// the depth_saliency cases (outputs named as the fixture's, within its atol), make-tiny-model
// --kind dpt-hybrid | dpt | u2netp + depth / segment on a photo, and one-line errors.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "image/exif_test_files.h"
#include "image/image.h"
#include "image/image_io.h"
#include "io/safetensors.h"
#include "cli/debug_run_check.h"
#include "support/test_support.h"

namespace texture {
namespace {
namespace fs = std::filesystem;
using test::shell_quote;

fs::path fixture(const std::string& name) { return test::reference_dir() / "depth_saliency" / name; }

TEST(PhotoNetworksCli, DebugRunDepthEstimatorMatchesTheCases) {
  test::check_debug_run("depth-estimator", fixture("dpt_hybrid"), fixture("dpt_hybrid") / "case_2x64x64.safetensors",
                  {"predicted_depth", "depth_map"});
  // depth_map's atol doubled: the normalised map of the random fixture's flat depth
  // (tests/diffusion/depth_estimator_test.cpp, kDepthMapCpuScale).
  test::check_debug_run("depth-estimator", fixture("dpt_plain"), fixture("dpt_plain") / "case_1x96x96.safetensors",
                        {"predicted_depth", "depth_map"}, {{"depth_map", 2.0}});
}

TEST(PhotoNetworksCli, DebugRunSaliencyMatchesTheCase) {
  test::check_debug_run("saliency", fixture("u2netp"), fixture("u2netp") / "case_160x224.safetensors",
                  {"d0", "d1", "d2", "d3", "d4", "d5", "d6", "mask"});
}

fs::path write_photo(const fs::path& dir) {
  Image rgb(80, 60, 3);
  for (int y = 0; y < rgb.height; ++y)
    for (int x = 0; x < rgb.width; ++x)
      for (int c = 0; c < 3; ++c) rgb.at(x, y, c) = float((x * 3 + y * 5 + c * 40) % 255) / 255.f;
  const auto path = dir / "photo.png";
  save_png(path.string(), rgb);
  return path;
}

TEST(PhotoNetworksCli, TinyModelsDepthAndSegmentAPhoto) {
  const auto dir = test::temp_dir("cli_photo_tiny");
  const auto photo = write_photo(dir);
  for (const std::string kind : {"dpt-hybrid", "dpt"}) {
    const auto model = dir / kind;
    auto r = test::run_cli("make-tiny-model --kind " + kind + " " + shell_quote(model.string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    ASSERT_TRUE(fs::exists(model / "config.json"));
    ASSERT_TRUE(fs::exists(model / "preprocessor_config.json"));
    const auto out = dir / (kind + ".png");
    r = test::run_cli("depth " + shell_quote(photo.string()) + " -o " + shell_quote(out.string()) +
                      " --depth-estimator " + shell_quote(model.string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const Image depth = load_image(out.string());
    EXPECT_EQ(depth.width, 80);
    EXPECT_EQ(depth.height, 60);
    const auto cond = dir / (kind + "_cond.png");
    r = test::run_cli("depth " + shell_quote(photo.string()) + " -o " + shell_quote(cond.string()) +
                      " --latent-size 8 --dtype bf16 --depth-estimator " + shell_quote(model.string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(load_image(cond.string()).width, 8);
  }
  const auto u2 = dir / "u2netp";
  auto r = test::run_cli("make-tiny-model --kind u2netp " + shell_quote(u2.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto mask_path = dir / "mask.png";
  r = test::run_cli("segment " + shell_quote(photo.string()) + " -o " + shell_quote(mask_path.string()) +
                    " --saliency-model " + shell_quote(u2.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image mask = load_image(mask_path.string());
  EXPECT_EQ(mask.width, 80);
  EXPECT_EQ(mask.height, 60);
  EXPECT_EQ(mask.channels, 1);

  // A phone JPEG (stored 80x60, EXIF Orientation 8): the mask and the depth are of the photo
  // as displayed, 60x80.
  const auto phone = dir / "phone.jpg";
  test::write_jpeg_with_orientation(phone, load_image(photo.string()), 8);
  r = test::run_cli("segment " + shell_quote(phone.string()) + " -o " + shell_quote((dir / "phone_mask.png").string()) +
                    " --saliency-model " + shell_quote(u2.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image phone_mask = load_image((dir / "phone_mask.png").string());
  EXPECT_EQ(phone_mask.width, 60);
  EXPECT_EQ(phone_mask.height, 80);
  r = test::run_cli("depth " + shell_quote(phone.string()) + " -o " + shell_quote((dir / "phone_depth.png").string()) +
                    " --depth-estimator " + shell_quote((dir / "dpt").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image phone_depth = load_image((dir / "phone_depth.png").string());
  EXPECT_EQ(phone_depth.width, 60);
  EXPECT_EQ(phone_depth.height, 80);
}

TEST(PhotoNetworksCli, WrongModelsAreOneLineErrors) {
  const auto dir = test::temp_dir("cli_photo_err");
  const auto photo = write_photo(dir);
  const auto out = dir / "out.png";
  const std::vector<std::string> commands = {
      "depth " + shell_quote(photo.string()) + " -o " + shell_quote(out.string()) + " --depth-estimator " +
          shell_quote(fixture("u2netp").string()),
      "depth " + shell_quote(photo.string()) + " -o " + shell_quote(out.string()) + " --depth-estimator " +
          shell_quote((test::reference_dir() / "vae").string()),
      "segment " + shell_quote(photo.string()) + " -o " + shell_quote(out.string()) + " --saliency-model " +
          shell_quote(fixture("dpt_hybrid").string()),
      "segment " + shell_quote((dir / "missing.png").string()) + " -o " + shell_quote(out.string()) +
          " --saliency-model " + shell_quote(fixture("u2netp").string()),
  };
  for (const auto& cmd : commands) {
    const auto r = test::run_cli(cmd);
    EXPECT_EQ(r.exit_code, 1) << cmd;
    EXPECT_FALSE(r.signaled) << cmd;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  EXPECT_FALSE(fs::exists(out));  // nothing half-written
}

}  // namespace
}  // namespace texture
