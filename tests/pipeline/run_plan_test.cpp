// The run rules in the pipeline (pipeline/run_plan.h, issue 26), without the CLI: a new paint
// records its mesh, models and config; a resume with nothing given takes all of it from
// RUN/run.json; a setting given again must match, or it is a one-line error; a folder that
// holds a run is not painted into again.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "core/error.h"
#include "pipeline/run_manifest.h"
#include "pipeline/run_plan.h"
#include "pipeline_fixtures.h"

namespace texture {
namespace {

namespace fs = std::filesystem;

PaintRequest new_paint(const fs::path& run_dir) {
  PaintRequest o;
  o.mesh = (test::source_dir() / "examples" / "vase.obj").string();
  o.run_dir = run_dir.string();
  o.prompt = "a glazed vase";
  o.seed = 3;
  o.depth_model = (test::tiny_models_dir() / "depth").string();
  o.inpaint_model = (test::tiny_models_dir() / "inpaint").string();
  return o;
}

TEST(RunPlan, ResumeTakesTheRecordedRunAndRefusesOtherSettings) {
  const fs::path dir = test::temp_dir("run_plan") / "run";
  PaintRequest first = new_paint(dir);
  RunPlan plan = plan_run(first, {"mesh", "output", "prompt", "seed"}, {"texture", "paint"}, "paint");
  EXPECT_TRUE(plan.write_manifest);
  EXPECT_EQ(plan.run.config.guide.seed, 3);
  record_run(plan);
  ASSERT_TRUE(load_run_manifest(dir));

  PaintRequest again;
  again.resume_dir = dir.string();
  const RunPlan resumed = plan_run(again, {}, {}, "paint");
  EXPECT_FALSE(resumed.write_manifest);
  EXPECT_EQ(resumed.run.config.guide.seed, 3);
  EXPECT_EQ(resumed.run.config.guide.prompt, "a glazed vase");
  EXPECT_EQ(fs::path(again.mesh), fs::weakly_canonical(first.mesh));
  EXPECT_EQ(fs::path(again.depth_model), fs::weakly_canonical(first.depth_model));

  PaintRequest other_seed;
  other_seed.resume_dir = dir.string();
  other_seed.seed = 4;
  try {
    plan_run(other_seed, {"seed"}, {}, "paint");
    FAIL() << "a resume with another seed was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("guide.seed = 4, the run has 3"), std::string::npos) << e.what();
  }
  PaintRequest as_edit;
  as_edit.resume_dir = dir.string();
  EXPECT_THROW(plan_run(as_edit, {}, {}, "edit"), Error) << "a paint run resumed as an edit";

  PaintRequest into_it = new_paint(dir);
  EXPECT_THROW(plan_run(into_it, {"mesh", "output", "prompt"}, {}, "paint"), Error);
}

}  // namespace
}  // namespace texture
