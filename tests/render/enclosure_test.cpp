// The enclosed surface (render/enclosure.h, issue 28): a cube inside a cube is hidden from every
// outside eye, so its area share is enclosed, and the coverage fractions are of the outer cube
// alone. Expected values come from the geometry (the two cubes' areas).
#include <gtest/gtest.h>

#include "core/error.h"
#include "render/coverage_test_meshes.h"
#include "render/enclosure.h"
#include "render/view_planner.h"

namespace texture {
namespace {

Mesh box_in_box() {
  std::vector<test::Quad> quads = test::box_quads(Eigen::Vector3f::Constant(-0.3f), Eigen::Vector3f::Constant(0.3f));
  const auto inner = test::box_quads(Eigen::Vector3f::Constant(-0.15f), Eigen::Vector3f::Constant(0.15f));
  quads.insert(quads.end(), inner.begin(), inner.end());
  return test::mesh_from_quads(quads);
}

TEST(Enclosure, ACubeInsideACubeIsEnclosed) {
  const Mesh mesh = box_in_box();
  CoverageConfig c;
  const SurfaceSamples samples = sample_surface(mesh, 40000);
  const OutsideVisibility v = outside_visibility(mesh, samples, c);
  EXPECT_EQ(v.cameras(), c.enclosure_directions * static_cast<int>(c.enclosure_distances.size()));
  // Areas 6 * 0.15^2 * 4 inside and 6 * 0.3^2 * 4 outside: 0.0225 / 0.1125.
  EXPECT_NEAR(v.enclosed_fraction, 0.2, 0.005);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const bool inner = samples.position[i].cwiseAbs().maxCoeff() < 0.2f;
    EXPECT_EQ(v.visible[i] == 0.f, inner) << i;
    if ((v.visible[i] == 0.f) != inner) break;
  }
  // A single cube: nothing enclosed.
  const Mesh cube = test::cube_mesh(Eigen::Vector3f::Zero(), 0.3f);
  EXPECT_NEAR(outside_visibility(cube, sample_surface(cube, 10000), c).enclosed_fraction, 0.0, 1e-9);
}

TEST(Enclosure, CoverageIsOfTheVisibleSurface) {
  MethodConfig c;
  c.camera.look_at = {0.f, 0.f, 0.f};
  c.coverage.samples = 40000;
  const Mesh mesh = box_in_box();  // the planner keeps a reference
  ViewPlanner p(mesh, c);
  EXPECT_NEAR(p.enclosed_fraction(), 0.2, 0.005);
  for (const ViewSpec& v : std::vector<ViewSpec>{{0, 90, 1.5f}, {90, 90, 1.5f}, {180, 90, 1.5f}, {270, 90, 1.5f},
                                                 {0, 0.5f, 1.5f}, {0, 179.5f, 1.5f}})
    p.record(v);
  // The six face-on views see the whole outer cube: nothing visible is left unseen, though the
  // inner cube (a fifth of the surface) was never seen.
  EXPECT_LT(p.unseen_fraction(), 0.002);
  // Off, the inner cube counts as unseen.
  c.coverage.enclosure_directions = 0;
  ViewPlanner off(mesh, c);
  EXPECT_EQ(off.enclosed_fraction(), 0.0);
}

TEST(Enclosure, RejectsEyesInsideTheSphere) {
  const Mesh cube = test::cube_mesh(Eigen::Vector3f::Zero(), 0.3f);
  CoverageConfig c;
  c.enclosure_distances = {1.f};
  EXPECT_THROW(outside_visibility(cube, sample_surface(cube, 100), c), Error);
  c.enclosure_distances = {2.f};
  c.enclosure_render_size = 8;
  EXPECT_THROW(outside_visibility(cube, sample_surface(cube, 100), c), Error);
}

}  // namespace
}  // namespace texture
