#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Geometry>

#include "core/error.h"
#include "core/method_config.h"
#include "render/camera.h"

namespace texture {
namespace {

constexpr float kPi = 3.14159265358979f;

TEST(Camera, OrbitEyeFollowsMethodFormula) {
  const CameraConfig config;
  // eye = r (sin p sin a, cos p, sin p cos a): computed here by hand for a few views.
  struct Case {
    ViewSpec view;
    Eigen::Vector3f eye;
  } cases[] = {
      {{0, 60, 1.5f}, {0.f, 0.75f, 1.5f * std::sqrt(3.f) / 2.f}},
      {{90, 60, 1.5f}, {1.5f * std::sqrt(3.f) / 2.f, 0.75f, 0.f}},
      {{180, 90, 2.f}, {0.f, 0.f, -2.f}},
      {{270, 30, 1.f}, {-0.5f, std::sqrt(3.f) / 2.f, 0.f}},
  };
  for (const auto& c : cases) {
    const Camera cam = orbit_camera(c.view, config, 64);
    EXPECT_NEAR((cam.eye - c.eye).norm(), 0.f, 1e-5f) << c.view.azimuth_deg << "," << c.view.polar_deg;
    EXPECT_NEAR((cam.target - Eigen::Vector3f(0.f, 0.25f, 0.f)).norm(), 0.f, 0.f);
    EXPECT_EQ(cam.width, 64);
    EXPECT_EQ(cam.height, 64);
    EXPECT_FLOAT_EQ(cam.fov_deg, 60.f);
  }
}

TEST(Camera, BasisLooksAtTargetWithUpY) {
  const Camera cam = orbit_camera({45, 60, 1.5f}, CameraConfig(), 100);
  const Eigen::Vector3f f = cam.forward(), r = cam.right(), u = cam.camera_up();
  EXPECT_NEAR((f - (cam.target - cam.eye).normalized()).norm(), 0.f, 1e-6f);
  EXPECT_NEAR(f.dot(r), 0.f, 1e-6f);
  EXPECT_NEAR(f.dot(u), 0.f, 1e-6f);
  EXPECT_NEAR(r.dot(u), 0.f, 1e-6f);
  EXPECT_NEAR(r.y(), 0.f, 1e-6f);  // right is horizontal
  EXPECT_GT(u.y(), 0.f);           // image up is world up-ish
  // Right-handed: right x up = backward (camera looks down -z).
  EXPECT_NEAR((r.cross(u) - cam.backward()).norm(), 0.f, 1e-6f);
}

TEST(Camera, ViewMatrixMapsEyeToOriginAndTargetDownMinusZ) {
  const Camera cam = orbit_camera({315, 70, 1.3f}, CameraConfig(), 100);
  const Eigen::Matrix4f v = cam.view_matrix();
  const Eigen::Vector4f eye = v * cam.eye.homogeneous();
  const Eigen::Vector4f target = v * cam.target.homogeneous();
  EXPECT_NEAR(eye.head<3>().norm(), 0.f, 1e-5f);
  EXPECT_NEAR(target.x(), 0.f, 1e-5f);
  EXPECT_NEAR(target.y(), 0.f, 1e-5f);
  EXPECT_NEAR(target.z(), -(cam.target - cam.eye).norm(), 1e-5f);
  EXPECT_NEAR((cam.to_camera(cam.target) - target.head<3>()).norm(), 0.f, 1e-5f);
}

TEST(Camera, ProjectionPutsTargetAtCentreAndWorldUpAtTheTop) {
  Camera cam;  // level with the target, 2 units in front of it on +Z
  cam.eye = Eigen::Vector3f(0.f, 0.25f, 2.f);
  cam.target = Eigen::Vector3f(0.f, 0.25f, 0.f);
  cam.width = cam.height = 200;
  const Eigen::Vector3f c = cam.project(cam.target);
  EXPECT_NEAR(c.x(), 100.f, 1e-4f);
  EXPECT_NEAR(c.y(), 100.f, 1e-4f);
  EXPECT_NEAR(c.z(), 2.f, 1e-5f);
  // Seen from +Z, world +X is image right and world +Y is image up (smaller row).
  const Eigen::Vector3f above = cam.project(cam.target + Eigen::Vector3f(0.f, 0.1f, 0.f));
  const Eigen::Vector3f right = cam.project(cam.target + Eigen::Vector3f(0.1f, 0.f, 0.f));
  EXPECT_LT(above.y(), 100.f);
  EXPECT_GT(right.x(), 100.f);
  // The edge of a 60 degree vertical field of view: y / depth = tan 30 -> row 0.
  const float edge = 2.f * std::tan(30.f * kPi / 180.f);
  const Eigen::Vector3f top = cam.project(cam.eye + Eigen::Vector3f(0.f, edge, -2.f));
  EXPECT_NEAR(top.y(), 0.f, 1e-3f);
}

TEST(Camera, RayAndProjectAreInverse) {
  Camera cam = orbit_camera({120, 40, 1.7f}, CameraConfig(), 64);
  cam.width = 80;  // non-square: the vertical FOV stays, the horizontal one widens
  for (float px : {0.f, 10.5f, 40.f, 79.9f})
    for (float py : {0.f, 31.5f, 63.f}) {
      const Eigen::Vector3f p = cam.eye + 0.8f * cam.ray(px, py);
      const Eigen::Vector3f back = cam.project(p);
      EXPECT_NEAR(back.x(), px, 1e-3f);
      EXPECT_NEAR(back.y(), py, 1e-3f);
    }
}

TEST(Camera, ProjectionMatrixAgreesWithProject) {
  const Camera cam = orbit_camera({30, 50, 1.5f}, CameraConfig(), 128);
  const Eigen::Matrix4f pv = cam.projection_matrix(0.1f, 10.f) * cam.view_matrix();
  const Eigen::Vector3f world(0.1f, 0.3f, -0.05f);
  const Eigen::Vector4f clip = pv * world.homogeneous();
  const float xn = clip.x() / clip.w(), yn = clip.y() / clip.w(), zn = clip.z() / clip.w();
  const Eigen::Vector3f p = cam.project(world);
  EXPECT_NEAR((xn + 1.f) * 64.f, p.x(), 1e-3f);
  EXPECT_NEAR((1.f - yn) * 64.f, p.y(), 1e-3f);
  EXPECT_NEAR(clip.w(), p.z(), 1e-5f);
  EXPECT_GT(zn, -1.f);
  EXPECT_LT(zn, 1.f);
}

TEST(Camera, StraightDownViewHasAFiniteBasis) {
  const Camera cam = orbit_camera({0, 0, 1.5f}, CameraConfig(), 32);
  EXPECT_TRUE(cam.right().allFinite());
  EXPECT_NEAR(cam.right().x(), 1.f, 1e-6f);  // camera_check.py's fallback
  EXPECT_NEAR(cam.forward().dot(cam.camera_up()), 0.f, 1e-6f);
}

TEST(Camera, BadViewsAreErrors) {
  EXPECT_THROW(orbit_camera({0, 60, 0.f}, CameraConfig(), 32), Error);
  EXPECT_THROW(orbit_camera({NAN, 60, 1.f}, CameraConfig(), 32), Error);
  EXPECT_THROW(orbit_camera({0, 60, 1.f}, CameraConfig(), 0), Error);
}

TEST(DirectionWord, DefaultScheduleFixedRule) {
  const CameraConfig config;
  const char* expected[] = {"front", "left", "right", "left", "right", "left", "right", "back", "overhead", "bottom"};
  ASSERT_EQ(config.views.size(), 10u);
  for (std::size_t i = 0; i < config.views.size(); ++i)
    EXPECT_EQ(direction_word(config.views[i], config), expected[i]) << i;
}

TEST(DirectionWord, FixedSectorBoundaries) {
  const CameraConfig config;  // front_half 35, overhead 40
  auto word = [&](float az, float polar) { return direction_word({az, polar, 1.5f}, config); };
  EXPECT_EQ(word(34.9f, 60), "front");
  EXPECT_EQ(word(35.f, 60), "left");
  EXPECT_EQ(word(144.9f, 60), "left");
  EXPECT_EQ(word(145.f, 60), "back");
  EXPECT_EQ(word(214.9f, 60), "back");
  EXPECT_EQ(word(215.f, 60), "right");
  EXPECT_EQ(word(324.9f, 60), "right");
  EXPECT_EQ(word(325.f, 60), "front");
  EXPECT_EQ(word(-20.f, 60), "front");
  EXPECT_EQ(word(-90.f, 60), "right");  // = 270
  EXPECT_EQ(word(400.f, 60), "left");   // = 40
  EXPECT_EQ(word(90.f, 40.f), "overhead");
  EXPECT_EQ(word(90.f, 40.1f), "left");
  EXPECT_EQ(word(0.f, 140.f), "bottom");
}

TEST(DirectionWord, ReferenceRuleReproducesItsFrontFallThrough) {
  CameraConfig config;
  config.direction_rule = "reference";
  auto word = [&](float az, float polar) { return direction_word({az, polar, 1.5f}, config); };
  // Inside [0, 360) the reference's sectors agree with the fixed rule...
  for (float az : {0.f, 20.f, 35.f, 90.f, 145.f, 180.f, 215.f, 270.f, 325.f, 350.f}) {
    CameraConfig fixed;
    EXPECT_EQ(word(az, 60), direction_word({az, 60, 1.5f}, fixed)) << az;
  }
  // ...but outside it nothing is assigned and the default "front" remains.
  EXPECT_EQ(word(-90.f, 60), "front");
  EXPECT_EQ(word(400.f, 60), "front");
  EXPECT_EQ(word(-90.f, 30), "overhead");
  config.direction_rule = "nonsense";
  EXPECT_THROW(word(0, 60), Error);
}

TEST(ParseViewSpec, AcceptsTripletsAndRejectsGarbage) {
  const ViewSpec v = parse_view_spec("45,60.5,1.25");
  EXPECT_FLOAT_EQ(v.azimuth_deg, 45.f);
  EXPECT_FLOAT_EQ(v.polar_deg, 60.5f);
  EXPECT_FLOAT_EQ(v.radius, 1.25f);
  EXPECT_FLOAT_EQ(parse_view_spec("-30,0,2").azimuth_deg, -30.f);
  for (const char* bad : {"", "1,2", "1,2,3,4", "a,60,1.5", "0,60,", "0,60,0", "0,190,1.5", "0,nan,1.5", "0,60,1.5x"})
    EXPECT_THROW(parse_view_spec(bad), Error) << bad;
}

}  // namespace
}  // namespace texture
