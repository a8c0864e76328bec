// The report of a `--views auto` run (issue 17): the extra views the planner adds after the
// schedule are only in RUN/coverage.json and views/NN/; RUN/report.html lists them after the
// schedule's views, painted, with their images.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "flat_view_generator.h"
#include "pipeline/paint_run.h"
#include "render/coverage_test_meshes.h"
#include "support/test_support.h"

namespace texture {
namespace {

namespace fs = std::filesystem;


TEST(RunReportOfAutoViews, ListsTheExtraViewsWithTheirImages) {
  MethodConfig c;  // the pit of coverage_run_test: its floor needs an extra view from below
  c.camera.render_size = 256;
  c.crop.image_size = 64;
  c.atlas.texture_size = 64;
  c.guide.num_inference_steps = 1;
  c.guide.prompt = "a box";
  c.coverage.samples = 40000;
  c.coverage.views = "auto";
  PreparedMesh pit;
  pit.mesh = test::pit_test_mesh();
  PaintJob job;
  job.run_dir = test::temp_dir("report_auto_views") / "run";
  job.quiet = true;
  job.turntable_frames = 0;
  test::FlatViewGenerator gen(c.crop.image_size);
  ASSERT_TRUE(run_paint_job(pit, c, job, gen).complete);

  const auto coverage = nlohmann::json::parse(read_file_text(job.run_dir / "coverage.json"));
  const int extra = coverage.at("extra_views").get<int>();
  ASSERT_GE(extra, 1);
  const std::string html = read_file_text(job.run_dir / "report.html"), open = "id=\"report-data\">";
  const auto begin = html.find(open);
  ASSERT_NE(begin, std::string::npos);
  const auto end = html.find("</script>", begin);
  const auto page = nlohmann::json::parse(html.substr(begin + open.size(), end - begin - open.size()));
  const auto& views = page.at("views");
  ASSERT_EQ(views.size(), c.camera.views.size() + extra);
  for (std::size_t i = 0; i < views.size(); ++i) {
    const bool is_extra = i >= c.camera.views.size();
    EXPECT_EQ(views[i].value("extra", false), is_extra) << i;
    EXPECT_TRUE(views[i].at("painted").get<bool>()) << i;
    EXPECT_TRUE(views[i].at("images").contains("output")) << i;
    EXPECT_NEAR(views[i].at("polar").get<double>(), coverage["views"][i]["polar_deg"].get<double>(), 1e-3) << i;
    EXPECT_NEAR(views[i].at("azimuth").get<double>(), coverage["views"][i]["azimuth_deg"].get<double>(), 1e-3) << i;
  }
  EXPECT_EQ(views[c.camera.views.size()].at("direction"), "bottom");
}

}  // namespace
}  // namespace texture
