// Small scribbles through `texture edit` (issue 15), with tiny random-weight
// models: a 24 x 24 texel scribble on a 1024 atlas (under 1% of the view, which
// the reference's skip rule ignored) is repainted, with the texels around it,
// and nothing far from it changes; an edit that no view can apply says so and
// exits with code 3 (cli/run_state.h kExitNothingEdited).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "cli/paint_cli_fixtures.h"
#include "image/image_io.h"
#include "support/test_images.h"

namespace texture {
namespace {
using test::texel_diff;
namespace fs = std::filesystem;
using test::shell_quote;

constexpr int kN = 1024, kLo = 320,
              kHi = 704;  // the square's UVs: texels [320, 704)^2

struct SmallScribbleCli : ::testing::Test {
  void SetUp() override {
    dir = test::temp_dir(std::string("small_scribble_") +
                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    // A square facing the first view on the middle of the atlas (about a texel
    // per pixel in the 768 px view), so atlas distance is surface distance.
    const float lo = static_cast<float>(kLo) / kN, hi = static_cast<float>(kHi) / kN;
    std::ofstream(dir / "square.obj") << "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n"
                                      << "vt " << lo << " " << lo << "\nvt " << hi << " " << lo << "\nvt " << hi << " "
                                      << hi << "\nvt " << lo << " " << hi << "\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n";
    save_png((dir / "atlas.png").string(), test::gradient_atlas(kN));
    atlas = load_image_rgb((dir / "atlas.png").string());
    std::ofstream(dir / "edit.json") << R"({"camera": {"render_size": 768}, "crop": {"image_size": 64},)"
                                     << R"( "guide": {"num_inference_steps": 4, "dtype": "fp32"}})"
                                     << "\n";
  }
  // The atlas with a red `side` x `side` block at (x0, y0) (row 0 at the top of
  // the PNG).
  fs::path scribble(int x0, int y0, int side) {
    Image s = atlas;
    for (int y = y0; y < y0 + side; ++y)
      for (int x = x0; x < x0 + side; ++x) {
        float* p = &s.data[(static_cast<size_t>(y) * kN + x) * 3];
        p[0] = 1.f, p[1] = 0.f, p[2] = 0.f;
      }
    const fs::path path = dir / "scribble.png";
    save_png(path.string(), s);
    return path;
  }
  test::CliResult edit(const fs::path& scribble_png) {
    return test::run_cli("edit " + shell_quote((dir / "square.obj").string()) + " --texture " +
                             shell_quote((dir / "atlas.png").string()) + " --scribble " +
                             shell_quote(scribble_png.string()) + " --prompt 'a red spot' -o " +
                             shell_quote((dir / "run").string()) + " --config " +
                             shell_quote((dir / "edit.json").string()) + " --views '0,90,1.5' --turntable-frames 0" +
                             test::tiny_model_args(),
                         600);
  }
  fs::path dir;
  Image atlas;
};

TEST_F(SmallScribbleCli, A24TexelScribbleChangesTheTexelsAroundItAndNothingFarFromIt) {
  const int x0 = 500, y0 = 500, side = 24;
  const Image scribbled = load_image_rgb(scribble(x0, y0, side).string());
  const auto r = edit(dir / "scribble.png");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("skipped"), std::string::npos) << r.err;
  const Image out = load_image_rgb((dir / "run" / "texture.png").string());
  ASSERT_EQ(out.width, kN);
  // Random weights paint noise: a repainted texel keeps its scribbled colour
  // only by accident.
  int changed = 0, around = 0, around_changed = 0;
  for (int y = y0; y < y0 + side; ++y)
    for (int x = x0; x < x0 + side; ++x) changed += texel_diff(out, scribbled, x, y) > 2.f / 255.f;
  for (int y = y0 - 10; y < y0 + side + 10; ++y)
    for (int x = x0 - 10; x < x0 + side + 10; ++x) {
      if (x >= x0 && x < x0 + side && y >= y0 && y < y0 + side) continue;
      ++around;
      around_changed += texel_diff(out, scribbled, x, y) > 2.f / 255.f;
    }
  EXPECT_GE(changed, side * side * 9 / 10) << changed << " of " << side * side << " scribbled texels repainted";
  EXPECT_GE(around_changed, around * 8 / 10) << around_changed << " of " << around << " texels around it repainted";
  // The masks reach (edit_dilation + mask_dilation + blur_kernel) / 2 = 37
  // pixels, about as many texels, beyond the pixels showing the scribble: 48
  // texels away nothing changes.
  int far = 0;
  for (int y = kLo; y < kHi; ++y)
    for (int x = kLo; x < kHi; ++x) {
      if (x > x0 - 48 && x < x0 + side + 48 && y > y0 - 48 && y < y0 + side + 48) continue;
      ++far;
      ASSERT_LE(texel_diff(out, scribbled, x, y), 1.f / 255.f) << "texel " << x << "," << y << " far from the scribble";
    }
  EXPECT_GT(far, (kHi - kLo) * (kHi - kLo) / 2);
}

TEST_F(SmallScribbleCli, AnEditNoViewCanApplySaysSoAndExitsWithCode3) {
  // Texels outside the square's UVs: no view sees them.
  const auto r = edit(scribble(100, 100, 24));
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("nothing was edited"), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("texture.png"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace texture
