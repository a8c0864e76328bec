// Every case of tests/fixtures/reference/texture/{trimap,checkerboard,crop,depth,project_back},
// computed by the runners of paint/reference_case.h (the library functions the pipeline
// calls) and compared within each tensor's stated tolerance.
#include <gtest/gtest.h>

#include "core/error.h"
#include "nn/tools/reference_case.h"
#include "paint/parity_compare.h"

namespace texture {
namespace {

using Runner = void (*)(const SafetensorsFile&, SafetensorsWriter&);

// Runs `runner` on the case, writes the outputs to a file and reads them back, so that the
// comparison sees exactly what `texture debug run` would write.
std::shared_ptr<SafetensorsFile> run_case(const std::string& rel, Runner runner, const std::string& tag) {
  const auto in = SafetensorsFile::open(test::texture_case(rel).string());
  SafetensorsWriter w;
  runner(*in, w);
  const auto out = test::temp_dir("paint-parity-" + tag) / "out.safetensors";
  w.write(out.string());
  return SafetensorsFile::open(out.string());
}

struct Case {
  const char* file;
  Runner runner;
  int expected_tensors;
};

class ReferenceCase : public ::testing::TestWithParam<Case> {};

TEST_P(ReferenceCase, MatchesWithinTolerance) {
  const Case c = GetParam();
  const auto expected = SafetensorsFile::open(test::texture_case(c.file).string());
  std::string tag = c.file;
  for (char& ch : tag)
    if (ch == '/' || ch == '.') ch = '-';
  const auto actual = run_case(c.file, c.runner, tag);
  EXPECT_EQ(test::expect_matches_reference(*expected, *actual), c.expected_tensors);
}

void adam_runner(const SafetensorsFile& in, SafetensorsWriter& out) { run_project_back_case(in, out, "adam"); }

INSTANTIATE_TEST_SUITE_P(
    Texture, ReferenceCase,
    ::testing::Values(Case{"trimap/case_first_view.safetensors", run_trimap_case, 8},
                      Case{"trimap/case_later_view.safetensors", run_trimap_case, 8},
                      Case{"trimap/case_scribble_edit.safetensors", run_trimap_case, 9},
                      Case{"trimap/case_initial_texture.safetensors", run_trimap_case, 8},
                      Case{"checkerboard/case_later_view.safetensors", run_checkerboard_case, 1},
                      Case{"checkerboard/case_initial_texture.safetensors", run_checkerboard_case, 1},
                      Case{"crop/case_get_nonzero_region.safetensors", run_crop_case, 12},
                      Case{"depth/case_depth_prep.safetensors", run_depth_prep_case, 3},
                      Case{"project_back/case_later_view.safetensors", adam_runner, 17}));

// Our render of the stored cache reproduces the reference's renders of it (README: rgb_render
// 4.14e-07, z_normals_cache 6.28e-07; z_normals, mask and the crop box exactly).
TEST(ProjectBackCase, CacheRenderReproducesTheStoredRenders) {
  const auto in = SafetensorsFile::open(test::texture_case("project_back/case_later_view.safetensors").string());
  const auto out = run_case("project_back/case_later_view.safetensors", adam_runner, "pb-render");
  auto max_diff = [&](const std::string& mine, const std::string& theirs) {
    const auto a = out->get(mine).to_f64();
    const auto b = in->get(theirs).to_f64();
    EXPECT_EQ(a.size(), b.size()) << mine;
    double m = 0;
    for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) m = std::max(m, std::fabs(a[i] - b[i]));
    return m;
  };
  EXPECT_LE(max_diff("check.rgb_render", "rgb_render"), 2e-6);
  EXPECT_LE(max_diff("check.z_normals_cache", "z_normals_cache"), 2e-6);
  EXPECT_EQ(max_diff("check.z_normals", "z_normals"), 0.0);
  EXPECT_EQ(max_diff("check.object_mask", "object_mask"), 0.0);
  EXPECT_EQ(max_diff("check.crop_box", "crop_box"), 0.0);
}

// The direct solver on the same inputs reaches a loss no higher than the reference's 200 Adam
// steps (both losses evaluated by the same function, the reference's loss).
TEST(ProjectBackCase, DirectSolverLossIsNoHigherThanAdam) {
  const auto adam = run_case("project_back/case_later_view.safetensors", adam_runner, "pb-adam");
  const auto direct = run_case(
      "project_back/case_later_view.safetensors",
      [](const SafetensorsFile& in, SafetensorsWriter& out) { run_project_back_case(in, out, "direct"); }, "pb-direct");
  const auto la = adam->get("solver.loss").to_f64();
  const auto ld = direct->get("solver.loss").to_f64();
  ASSERT_EQ(la.size(), 3u);
  ASSERT_EQ(ld.size(), 3u);
  // The reference's last recorded loss (before step 200) is of the same order as ours.
  const auto curve = SafetensorsFile::open(test::texture_case("project_back/case_later_view.safetensors").string())
                         ->get("loss_curve")
                         .to_f64();
  EXPECT_LT(la[2], curve.back() * 1.01);
  EXPECT_LE(ld[0], la[0]) << "rgb term";
  EXPECT_LE(ld[1], la[1]) << "meta term";
  EXPECT_LE(ld[2], la[2]);
  std::printf("project_back fixture: adam loss %.6e (%.3f s), direct loss %.6e (%.3f s, %lld CG iterations)\n", la[2],
              adam->get("solver.seconds").to_f64()[0], ld[2], direct->get("solver.seconds").to_f64()[0],
              static_cast<long long>(direct->get("solver.iterations").to_i64()[0]));
}

TEST(ReferenceCaseInput, MissingTensorIsAnError) {
  // A trimap case fed to the crop runner has no mask.0: a clear error, not a crash.
  const auto in = SafetensorsFile::open(test::texture_case("trimap/case_first_view.safetensors").string());
  SafetensorsWriter w;
  EXPECT_THROW(run_crop_case(*in, w), Error);
  EXPECT_THROW(run_project_back_case(*in, w, "adam"), Error);
}

}  // namespace
}  // namespace texture
