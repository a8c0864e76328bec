// Coverage in a painting run (issue 18): RUN/coverage.json after every view,
// `--views auto` painting extra views, resume re-deriving them, editing aiming
// at the scribbled texels. The generator is a stub (a flat colour per view):
// these tests are about which views are painted.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "flat_view_generator.h"
#include "pipeline/paint_run.h"
#include "pipeline/run_dir.h"
#include "render/coverage_test_meshes.h"
#include "support/test_support.h"

namespace texture {
namespace {

namespace fs = std::filesystem;


MethodConfig run_config(const std::string &views) {
  MethodConfig c;
  c.camera.render_size = 256;
  c.crop.image_size = 64;
  c.atlas.texture_size = 64;
  c.guide.num_inference_steps = 1;
  c.guide.prompt = "a box";
  c.coverage.samples = 40000;
  c.coverage.views = views;
  return c;
}

PreparedMesh pit() {
  PreparedMesh p;
  p.mesh = test::pit_test_mesh();
  return p;
}

PaintJob quiet_job(const fs::path &dir) {
  PaintJob job;
  job.run_dir = dir;
  job.quiet = true;
  job.turntable_frames = 0;
  job.save_view_images = false;
  return job;
}

nlohmann::json coverage_of(const fs::path &dir) { return nlohmann::json::parse(read_file_text(dir / "coverage.json")); }

TEST(CoverageRun, FixedScheduleIsPaintedUnchangedAndMeasured) {
  const MethodConfig c = run_config("fixed");
  test::FlatViewGenerator gen(c.crop.image_size);
  const fs::path dir = test::temp_dir("coverage-fixed") / "run";
  const PaintOutcome out = run_paint_job(pit(), c, quiet_job(dir), gen);
  ASSERT_TRUE(out.complete);
  EXPECT_EQ(out.views_painted, 10);
  const auto j = coverage_of(dir);
  ASSERT_EQ(j.at("views").size(), c.camera.views.size());
  for (std::size_t i = 0; i < c.camera.views.size(); ++i) {
    EXPECT_EQ(j["views"][i]["azimuth_deg"].get<float>(), c.camera.views[i].azimuth_deg);
    EXPECT_EQ(j["views"][i]["polar_deg"].get<float>(), c.camera.views[i].polar_deg);
    EXPECT_FALSE(j["views"][i]["extra"].get<bool>());
  }
  EXPECT_GT(j.at("unseen_fraction").get<double>(),
            2 * c.coverage.unseen_target);  // the pit
  EXPECT_EQ(j.at("views_mode"), "fixed");
}

TEST(CoverageRun, AutoViewsPaintThePitAndResumeReDerivesThem) {
  const MethodConfig c = run_config("auto");
  test::FlatViewGenerator gen(c.crop.image_size);
  const fs::path root = test::temp_dir("coverage-auto");
  const PaintOutcome whole = run_paint_job(pit(), c, quiet_job(root / "whole"), gen);
  ASSERT_TRUE(whole.complete);
  const auto j = coverage_of(root / "whole");
  const int extra = j.at("extra_views").get<int>();
  EXPECT_GE(extra, 1);
  EXPECT_LE(extra, c.coverage.max_extra_views);
  EXPECT_EQ(whole.views_painted, 10 + extra);
  EXPECT_LE(j.at("unseen_fraction").get<double>(), c.coverage.unseen_target);
  EXPECT_TRUE(j["views"][10]["extra"].get<bool>());
  EXPECT_EQ(j["views"][10]["direction"], "bottom");

  // Interrupted after the first extra view, then resumed: the same views, the
  // same atlas.
  PaintJob job = quiet_job(root / "resumed");
  job.stop_after_views = 11;
  EXPECT_FALSE(run_paint_job(pit(), c, job, gen).complete);
  job.stop_after_views = -1;
  job.resume = true;
  const PaintOutcome rest = run_paint_job(pit(), c, job, gen);
  ASSERT_TRUE(rest.complete);
  EXPECT_EQ(rest.views_painted, whole.views_painted - 11);
  const auto r = coverage_of(root / "resumed");
  ASSERT_EQ(r.at("views").size(), j.at("views").size());
  for (std::size_t i = 0; i < j["views"].size(); ++i) {
    EXPECT_EQ(r["views"][i]["azimuth_deg"], j["views"][i]["azimuth_deg"]) << i;
    EXPECT_EQ(r["views"][i]["polar_deg"], j["views"][i]["polar_deg"]) << i;
  }
  const auto a = load_checkpoint(root / "whole"), b = load_checkpoint(root / "resumed");
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->state.texture.data, b->state.texture.data);
}

// A scribble on the pit's ceiling (the last quad's UV cell): the edit's extra
// views look up into the pit, because candidate scoring only counts the edited
// texels.
TEST(CoverageRun, ScribbleEditReachesTheScribbledTexels) {
  MethodConfig c = run_config("auto");
  test::FlatViewGenerator gen(c.crop.image_size);
  const int n = c.atlas.texture_size;
  const Image atlas(n, n, 3, 0.5f);
  Image scribble = atlas;
  // Cell 13 of the 4 x 4 UV grid: u in [0.25, 0.5], v in [0.75, 1] (rows from
  // the top).
  for (int y = 2; y < n / 4 - 2; ++y)
    for (int x = n / 4 + 2; x < n / 2 - 2; ++x) scribble.data[(static_cast<std::size_t>(y) * n + x) * 3] = 1.f;
  PaintJob job = quiet_job(test::temp_dir("coverage-edit") / "run");
  job.painter.trimap_mode = TrimapMode::scribble_edit;
  job.initial_texture = &scribble;
  job.reference_texture = &atlas;
  ASSERT_TRUE(run_paint_job(pit(), c, job, gen).complete);
  const auto j = coverage_of(job.run_dir);
  ASSERT_TRUE(j.contains("region"));
  EXPECT_GE(j.at("extra_views").get<int>(), 1);
  EXPECT_GT(j["views"][10]["polar_deg"].get<float>(), 160.f);
  // The whole ceiling is reached: seeing all of it needs a view within a few
  // degrees of the pit's axis, which the compass search around the nearest
  // candidate (10 degrees off) finds. (Without it 3.9% of the ceiling, one
  // corner, stayed unseen: no candidate looks that way.)
  EXPECT_LE(j["region"]["unseen_fraction"].get<double>(), c.coverage.unseen_target);
  EXPECT_GT(j["views"][9]["region_unseen_fraction"].get<double>(),
            0.5);  // fixed views miss the ceiling
}

}  // namespace
}  // namespace texture
