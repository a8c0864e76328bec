// Coverage of the surface by views and the automatic extra views (issue 18).
// Expected values come from geometry (which cube faces a camera sees, at what
// angle; the shadow of one plate on another), not from the code under test.
#include "render/coverage.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "io/mesh_io.h"
#include "render/camera.h"
#include "render/coverage_report.h"
#include "render/coverage_test_meshes.h"
#include "render/rasterizer.h"
#include "render/view_planner.h"
#include "support/test_support.h"

namespace texture {
namespace {

MethodConfig centred_config(int render_size = 256) {
  MethodConfig c;
  c.camera.look_at = {0.f, 0.f, 0.f};  // the eye orbits the origin: views straight at the cube
  c.camera.render_size = render_size;
  c.coverage.samples = 60000;
  return c;
}

ViewPlanner planner_with(const Mesh &mesh, const MethodConfig &c, const std::vector<ViewSpec> &views) {
  ViewPlanner p(mesh, c);
  for (const ViewSpec &v : views) p.record(v);
  return p;
}

TEST(SurfaceSamples, CoverEveryFaceAndWeighByArea) {
  const Mesh cube = test::cube_mesh(Eigen::Vector3f::Zero(), 0.3f);
  const SurfaceSamples s = sample_surface(cube, 1000);
  std::vector<double> per_face(cube.faces.size(), 0.0);
  double total = 0;
  for (std::size_t i = 0; i < s.size(); ++i) per_face[s.face[i]] += s.weight[i], total += s.weight[i];
  EXPECT_NEAR(total, 1.0, 1e-5);
  for (double w : per_face) EXPECT_NEAR(w, 1.0 / cube.faces.size(), 1e-6);  // all triangles equal
  EXPECT_GE(s.size(), 900u);
  EXPECT_GE(sample_surface(cube, 1).size(),
            cube.faces.size());  // never fewer than one per face
}

// Looking straight at the +z face: it is seen face-on, the other five not at
// all.
TEST(Coverage, CubeSeenFaceOnShowsOneFace) {
  const MethodConfig c = centred_config();
  const ViewPlanner p = planner_with(test::cube_mesh(Eigen::Vector3f::Zero(), 0.3f), c, {{0, 90, 1.5f}});
  EXPECT_NEAR(p.unseen_fraction(), 5.0 / 6.0, 0.004);
  EXPECT_NEAR(p.grazing_fraction(), 0.0, 0.001);
  EXPECT_NEAR(p.steps()[0].new_area_fraction, 1.0 / 6.0, 0.004);
}

// From azimuth 70 the +z face is at cos 70 = 0.34 (grazing) and the +x face at
// cos 20 = 0.94; a second, face-on view of +z cures the grazing area and sees
// nothing new.
TEST(Coverage, CubeFromAnAngleIsGrazingUntilAFaceOnView) {
  const MethodConfig c = centred_config();
  const Mesh cube = test::cube_mesh(Eigen::Vector3f::Zero(), 0.3f);
  ViewPlanner p(cube, c);
  p.record({70, 90, 1.5f});
  EXPECT_NEAR(p.unseen_fraction(), 4.0 / 6.0, 0.004);
  EXPECT_NEAR(p.grazing_fraction(), 1.0 / 6.0, 0.004);
  p.record({0, 90, 1.5f});
  EXPECT_NEAR(p.unseen_fraction(), 4.0 / 6.0, 0.004);
  EXPECT_NEAR(p.grazing_fraction(), 0.0,
              0.004);  // the face-on view's silhouette pixels
  EXPECT_NEAR(p.steps()[1].new_area_fraction, 0.0, 0.002);
  // The grazing threshold is the config's: at 0.3 the +z face seen at cos 0.34
  // counts as well seen.
  MethodConfig loose = c;
  loose.coverage.grazing_cos = 0.3f;
  EXPECT_NEAR(planner_with(cube, loose, {{70, 90, 1.5f}}).grazing_fraction(), 0.0, 0.002);
}

// Occlusion counts: a 0.5 x 0.5 plate 0.2 in front of a 1 x 1 plate hides the
// back plate's part inside its shadow from the eye, (0.5 * 1.5 / 1.3)^2 of
// area.
TEST(Coverage, OccludedAreaIsUnseen) {
  const MethodConfig c = centred_config(512);
  auto plate = [](float half, float z) {
    return test::Quad{Eigen::Vector3f(-half, -half, z), Eigen::Vector3f(half, -half, z), Eigen::Vector3f(half, half, z),
                      Eigen::Vector3f(-half, half, z)};
  };
  const Mesh mesh = test::mesh_from_quads({plate(0.5f, 0.f), plate(0.25f, 0.2f)}, 8);
  const ViewPlanner p = planner_with(mesh, c, {{0, 90, 1.5f}});
  const double shadow = std::pow(0.5 * 1.5 / 1.3, 2.0);
  // Tolerance: samples within a pixel of the shadow's edge count as seen
  // (coverage.h).
  EXPECT_NEAR(p.unseen_fraction(), shadow / 1.25, 0.006);
  EXPECT_NEAR(p.grazing_fraction(), 0.0, 0.001);
}

std::vector<ViewSpec> extra_views(const ViewPlanner &p) {
  std::vector<ViewSpec> out;
  for (const CoverageStep &s : p.steps())
    if (s.extra) out.push_back(s.view);
  return out;
}

ViewPlanner plan(const Mesh &mesh, const MethodConfig &c) {
  ViewPlanner p(mesh, c);
  for (const ViewSpec &v : c.camera.views) p.record(v);
  while (const auto v = p.next_extra_view()) p.record(*v);
  return p;
}

MethodConfig pit_config() {
  MethodConfig c;
  c.camera.render_size = 384;
  c.coverage.samples = 60000;
  return c;
}

Mesh pit_mesh() { return test::pit_test_mesh(); }

// The pit's ceiling and upper walls are out of sight of the 10 fixed views;
// auto views reach them and bring the unseen area under its target with at most
// max_extra_views views.
TEST(ViewPlanner, AutoViewsSeeIntoAPitTheFixedScheduleMisses) {
  MethodConfig fixed = pit_config();
  const Mesh mesh = pit_mesh();
  const ViewPlanner before = plan(mesh, fixed);
  EXPECT_GT(before.unseen_fraction(), 2 * fixed.coverage.unseen_target);
  EXPECT_EQ(before.steps().size(),
            fixed.camera.views.size());  // fixed: nothing added
  EXPECT_TRUE(extra_views(before).empty());

  MethodConfig automatic = fixed;
  automatic.coverage.views = "auto";
  const ViewPlanner after = plan(mesh, automatic);
  EXPECT_LE(after.unseen_fraction(), automatic.coverage.unseen_target);
  const auto added = extra_views(after);
  ASSERT_FALSE(added.empty());
  EXPECT_LE(static_cast<int>(added.size()), automatic.coverage.max_extra_views);
  // The fixed views come first, unchanged.
  for (std::size_t i = 0; i < fixed.camera.views.size(); ++i) {
    EXPECT_EQ(after.steps()[i].view.azimuth_deg, fixed.camera.views[i].azimuth_deg);
    EXPECT_EQ(after.steps()[i].view.polar_deg, fixed.camera.views[i].polar_deg);
    EXPECT_FALSE(after.steps()[i].extra);
  }
  // A pit opening downward is seen from below.
  EXPECT_GT(added[0].polar_deg, 150.f);
  EXPECT_EQ(after.steps()[fixed.camera.views.size()].direction, "bottom");
  EXPECT_FALSE(after.stop_reason().empty());
}

TEST(ViewPlanner, ExtraViewsAreDeterministic) {
  MethodConfig c = pit_config();
  c.coverage.views = "auto";
  const Mesh mesh = pit_mesh();
  const auto a = extra_views(plan(mesh, c)), b = extra_views(plan(mesh, c));
  ASSERT_EQ(a.size(), b.size());
  ASSERT_FALSE(a.empty());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].azimuth_deg, b[i].azimuth_deg);
    EXPECT_EQ(a[i].polar_deg, b[i].polar_deg);
    EXPECT_EQ(a[i].radius, b[i].radius);
  }
}

// Targets already met (six face-on views of a cube): no view is added.
TEST(ViewPlanner, StopsWhenTargetsAreMet) {
  MethodConfig c = centred_config();
  c.camera.views = {{0, 90, 1.5f},   {90, 90, 1.5f},  {180, 90, 1.5f},
                    {270, 90, 1.5f}, {0, 0.5f, 1.5f}, {0, 179.5f, 1.5f}};
  c.coverage.views = "auto";
  const ViewPlanner p = plan(test::cube_mesh(Eigen::Vector3f::Zero(), 0.3f), c);
  EXPECT_LT(p.unseen_fraction(), 0.005);
  EXPECT_TRUE(extra_views(p).empty()) << coverage_summary(p) << " / " << p.stop_reason();
  EXPECT_NE(p.stop_reason().find("targets met"), std::string::npos) << p.stop_reason();
}

// Editing: with a region (the cube's -y face) the planner looks for views of
// that face only.
TEST(ViewPlanner, RegionRestrictsTheChoiceToItsArea) {
  MethodConfig c = centred_config();
  c.camera.views = {{0, 90, 1.5f}};
  c.coverage.views = "auto";
  c.coverage.max_extra_views = 1;
  const Mesh cube = test::cube_mesh(Eigen::Vector3f::Zero(), 0.3f);
  ViewPlanner p(cube, c);
  std::vector<float> region(p.samples().size(), 0.f);
  for (std::size_t i = 0; i < region.size(); ++i) region[i] = p.samples().position[i].y() < -0.2999f;
  p.set_region(region);
  p.record(c.camera.views[0]);
  const auto v = p.next_extra_view();
  ASSERT_TRUE(v);
  EXPECT_GT(v->polar_deg,
            148.f);  // looks up at the bottom face, nearly face-on (cos >= 0.866)
  p.record(*v);
  EXPECT_LT(p.steps().back().region_unseen_fraction, 0.01);
  EXPECT_NEAR(p.region_area_fraction(), 1.0 / 6.0, 0.002);
}

// The pit's ceiling as the region: only a view within a few degrees of straight
// below sees all of it, and no candidate of the 64 is closer than 10 degrees.
// The compass search around the best candidate finds one that does; without it
// (refine_rings 0) one extra view leaves part of the ceiling unseen.
TEST(ViewPlanner, RefinementFindsTheViewIntoANarrowOpening) {
  const Mesh mesh = pit_mesh();
  auto first_extra = [&](int rings) {
    MethodConfig c = pit_config();
    c.coverage.views = "auto";
    c.coverage.refine_rings = rings;
    ViewPlanner p(mesh, c);
    std::vector<float> ceiling(p.samples().size(), 0.f);
    const float top = 0.25f - 0.3f + 0.35f;  // pit_test_mesh: box bottom + pit depth
    for (std::size_t i = 0; i < ceiling.size(); ++i)
      ceiling[i] = std::fabs(p.samples().position[i].y() - top) < 1e-4f &&
                   std::fabs(p.samples().position[i].x()) < 0.08f && std::fabs(p.samples().position[i].z()) < 0.08f;
    p.set_region(ceiling);
    for (const ViewSpec &v : c.camera.views) p.record(v);
    const auto v = p.next_extra_view();
    EXPECT_TRUE(v);
    p.record(*v);
    return std::make_pair(*v, p.steps().back().region_unseen_fraction);
  };
  const auto [coarse, coarse_unseen] = first_extra(0);
  const auto [refined, refined_unseen] = first_extra(3);
  EXPECT_LT(coarse.polar_deg,
            171.f);  // the nearest candidate, 10 degrees off the axis
  EXPECT_GT(coarse_unseen, 0.1) << coarse.azimuth_deg << "/" << coarse.polar_deg;
  EXPECT_GT(refined.polar_deg, 174.f);
  EXPECT_LT(refined_unseen, 0.02) << refined.azimuth_deg << "/" << refined.polar_deg;  // the rim, within a pixel
}

TEST(ViewPlanner, CandidatesAtEveryDistanceFactor) {
  const auto views = candidate_views({{0, 60, 1.5f}, {10, 60, 1.2f}}, 10, {1.f, 2.f});
  ASSERT_EQ(views.size(), 40u);
  EXPECT_EQ(views[0].radius, 1.5f);
  EXPECT_EQ(views[10].radius, 1.2f);
  EXPECT_EQ(views[20].radius, 3.f);
  EXPECT_EQ(views[30].radius, 2.4f);
  MethodConfig c = centred_config();
  c.coverage.candidate_distances = {};
  const Mesh cube = test::cube_mesh(Eigen::Vector3f::Zero(), 0.3f);
  EXPECT_THROW(ViewPlanner(cube, c), Error);
  c.coverage.candidate_distances = {1.f};
  c.coverage.refine_rings = -1;
  EXPECT_THROW(ViewPlanner(cube, c), Error);
}

TEST(ViewPlanner, FibonacciCandidatesAtEveryScheduleRadius) {
  const auto views = candidate_views({{0, 60, 1.5f}, {10, 60, 1.2f}, {20, 60, 1.5f}}, 50);
  ASSERT_EQ(views.size(), 100u);
  double mean_y = 0;
  for (int i = 0; i < 50; ++i) mean_y += std::cos(views[i].polar_deg * 3.14159265 / 180.0);
  EXPECT_NEAR(mean_y / 50, 0.0,
              0.01);  // evenly over the sphere, not one hemisphere
  EXPECT_EQ(views[0].radius, 1.5f);
  EXPECT_EQ(views[50].radius, 1.2f);
}

TEST(ViewPlanner, ReportHasTheDocumentedKeys) {
  MethodConfig c = centred_config();
  const ViewPlanner p = planner_with(test::cube_mesh(Eigen::Vector3f::Zero(), 0.3f), c, {{0, 90, 1.5f}});
  const nlohmann::json j = coverage_json(p);
  EXPECT_NEAR(j.at("unseen_fraction").get<double>(), p.unseen_fraction(), 1e-12);
  EXPECT_NEAR(j.at("grazing_fraction").get<double>(), p.grazing_fraction(), 1e-12);
  const auto &v = j.at("views").at(0);
  for (const char *key : {"index", "azimuth_deg", "polar_deg", "radius", "new_area_fraction", "unseen_fraction",
                          "grazing_fraction", "extra"})
    EXPECT_TRUE(v.contains(key)) << key;
  EXPECT_EQ(v.at("extra").get<bool>(), false);
}

TEST(ViewPlanner, RejectsABadConfig) {
  MethodConfig c = centred_config();
  c.coverage.views = "sometimes";
  const Mesh cube = test::cube_mesh(Eigen::Vector3f::Zero(), 0.3f);
  EXPECT_THROW(ViewPlanner(cube, c), Error);
}

}  // namespace
}  // namespace texture

namespace texture {
namespace {

// The summary line leads with what the views saw of the whole surface, and names the enclosed
// part and `--views auto` when much of the visible surface was missed (the bundled vase: its
// inside, seen only through the mouth).
TEST(CoverageSummary, VaseLeadsWithWhatTheViewsSaw) {
  MethodConfig c;
  c.camera.render_size = 256;
  c.coverage.samples = 20000;
  Mesh vase = load_mesh((test::source_dir() / "examples" / "vase.obj").string());
  normalize_mesh(vase, c.geometry.normalize_scale, c.geometry.normalize_y_shift);
  const ViewPlanner p = plan(vase, c);
  const std::string line = coverage_summary(p);
  const double seen = (1 - p.enclosed_fraction()) * (1 - p.unseen_fraction());
  char expected[64];
  std::snprintf(expected, sizeof expected, "coverage: 10 view(s) (0 extra) saw %.1f%% of the surface", 100 * seen);
  EXPECT_EQ(line.rfind(expected, 0), 0u) << line;
  EXPECT_GT(p.unseen_fraction(), 0.05) << line;
  EXPECT_NE(line.find("(--views auto adds views for it)"), std::string::npos) << line;
  EXPECT_NE(line.find("of the surface enclosed"), std::string::npos) << line;
  EXPECT_NE(line.find("filled from the painted surface around it"), std::string::npos) << line;
}

}  // namespace
}  // namespace texture
