// `texture edit` through the binary (issue 7): text refinement of an existing texture with tiny
// random-weight models, and the bad inputs (scribble of another size, a scribble identical to
// the atlas, a mesh without UVs). The scribble invariants are checked in-process in
// tests/pipeline/edit_test.cpp, where the per-view masks are at hand.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "support/test_images.h"
#include "cli/paint_cli_fixtures.h"
#include "core/method_config.h"
#include "image/image_io.h"
#include "image/ops.h"
#include "pipeline/paint_run.h"
#include "render/camera.h"
#include "render/rasterizer.h"

namespace texture {
namespace {
namespace fs = std::filesystem;
using test::shell_quote;

std::string vase() { return (test::source_dir() / "examples" / "vase.obj").string(); }

using test::gradient_atlas;

using test::nonempty_lines;

struct EditCli : ::testing::Test {
  void SetUp() override {
    dir = test::temp_dir(std::string("edit_cli_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    atlas = gradient_atlas(64);
    save_png((dir / "atlas.png").string(), atlas);
    atlas = load_image_rgb((dir / "atlas.png").string());  // the 8-bit values the CLI reads
  }
  std::string edit_args(const std::string& mesh, const std::string& extra) const {
    return "edit " + shell_quote(mesh) + " --texture " + shell_quote((dir / "atlas.png").string()) +
           " --prompt 'a glazed vase' -o " + shell_quote((dir / "run").string()) + " --config " +
           shell_quote(test::fast_paint_config(dir).string()) + test::tiny_model_args() + " " + extra;
  }
  fs::path dir;
  Image atlas;
};

TEST_F(EditCli, ScribbleOfAnotherSizeIsAOneLineError) {
  save_png((dir / "small.png").string(), gradient_atlas(32));
  const auto r = test::run_cli(edit_args(vase(), "--scribble " + shell_quote((dir / "small.png").string())));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(nonempty_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("small.png"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("32x32"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "run"));
}

TEST_F(EditCli, ScribbleIdenticalToTheAtlasIsNothingToEdit) {
  // Identical, and changed by less than the edit threshold (L1 0.094 <
  // trimap.edit_change_l1 = 0.1, in 8-bit steps): both are nothing to edit,
  // with no output at all, and exit code 3 (nothing edited; cli/run_state.h).
  Image faint = atlas;
  for (float& v : faint.data) v = std::min(1.f, v + 8.f / 255.f);
  save_png((dir / "faint.png").string(), faint);
  for (const char* scribble : {"atlas.png", "faint.png"}) {
    const auto r = test::run_cli(edit_args(vase(), "--scribble " + shell_quote((dir / scribble).string())));
    EXPECT_EQ(r.exit_code, 3) << scribble << ": " << r.err;
    EXPECT_NE(r.out.find("nothing to edit"), std::string::npos) << scribble << ": " << r.out;
    EXPECT_FALSE(fs::exists(dir / "run")) << scribble;
  }
  EXPECT_GE(MethodConfig{}.trimap.edit_change_l1, 3 * 8.f / 255.f);  // the faint scribble is below it
}

TEST_F(EditCli, MeshWithoutUvsIsAOneLineError) {
  // An OFF file has no UVs, so no atlas can belong to it.
  const fs::path off = dir / "tetra.off";
  test::write_text(off, "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  const auto r = test::run_cli(edit_args(off.string(), ""));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(nonempty_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("tetra.off"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("no UVs"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "run" / "texture.png"));
}

TEST_F(EditCli, TextRefinementCompletesAndChangesTheVisibleTexture) {
  const std::string views = "0,60,1.5;180,60,1.5";
  const auto r = test::run_cli(edit_args(vase(), "--views '" + views + "' --turntable-frames 2"), 600);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path run = dir / "run";
  for (const char* f : {"texture.png", "mesh.obj", "mesh.mtl", "mesh.glb", "turntable.png", "config.json",
                        "views/01/trimap.png", "views/02/atlas.png"})
    EXPECT_TRUE(fs::is_regular_file(run / f)) << f;
  const Image out = load_image_rgb((run / "texture.png").string());
  ASSERT_EQ(out.width, atlas.width);
  ASSERT_EQ(out.height, atlas.height);

  // Which texels the views see, from the run's own config and the mesh as the run prepares it:
  // `seen` = read by any object pixel (bilinear taps), `clear` = the texel nearest to a pixel
  // well inside the object (erode by the projection's erosion) that faces the camera (z-normal
  // above the refine threshold, so text refinement refines it from the first view on).
  const MethodConfig config = load_method_config((run / "config.json").string());
  const PreparedMesh mesh = prepare_mesh(vase(), MeshLoadOptions{"y", false}, config, UvPolicy::require);
  const int n = out.width;
  std::vector<std::uint8_t> seen(static_cast<size_t>(n) * n, 0), clear(seen.size(), 0);
  for (const ViewSpec& view : config.camera.views) {
    const RasterFrame frame = rasterize(mesh.mesh, orbit_camera(view, config.camera, config.camera.render_size));
    Mask object(frame.width, frame.height);
    object.data = frame.mask;
    const Mask inner = erode(erode(object, config.projection.mask_erosion), config.trimap.refine_opening);
    for (size_t i = 0; i < frame.pixels(); ++i) {
      if (!frame.mask[i]) continue;
      const float x = frame.uv[2 * i] * n - 0.5f, y = (1.f - frame.uv[2 * i + 1]) * n - 0.5f;
      const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
      for (int dy = 0; dy <= 1; ++dy)
        for (int dx = 0; dx <= 1; ++dx)
          seen[static_cast<size_t>(std::clamp(y0 + dy, 0, n - 1)) * n + std::clamp(x0 + dx, 0, n - 1)] = 1;
      if (inner.data[i] && frame.normal_z[i] > config.trimap.z_update_thr + 0.1f) {
        const int xx = std::clamp(static_cast<int>(std::lround(x)), 0, n - 1);
        const int yy = std::clamp(static_cast<int>(std::lround(y)), 0, n - 1);
        clear[static_cast<size_t>(yy) * n + xx] = 1;
      }
    }
  }
  size_t clear_count = 0, clear_changed = 0, unseen = 0;
  for (size_t t = 0; t < seen.size(); ++t) {
    float diff = 0.f;
    for (int c = 0; c < 3; ++c) diff = std::max(diff, std::fabs(out.data[t * 3 + c] - atlas.data[t * 3 + c]));
    if (clear[t]) {
      ++clear_count;
      clear_changed += diff > 2.f / 255.f;
    }
    if (!seen[t]) {
      ++unseen;
      EXPECT_LE(diff, 1.f / 255.f) << "texel " << t << " that no view sees changed";
    }
  }
  ASSERT_GT(clear_count, 50u);
  EXPECT_GT(unseen, 0u);
  // Random weights paint noise, so a refined texel keeps its input colour only by accident.
  EXPECT_GE(static_cast<double>(clear_changed), 0.9 * static_cast<double>(clear_count))
      << clear_changed << " of " << clear_count << " clearly visible texels changed";
}

}  // namespace
}  // namespace texture
