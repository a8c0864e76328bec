#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Geometry>
#include <random>

#include "core/error.h"
#include "render/camera.h"
#include "render/rasterizer.h"
#include "render_test_meshes.h"

namespace texture {
namespace {

using test::make_box;
using test::make_grid;
using test::make_sphere;

constexpr float kTan30 = 0.57735026919f;

Camera look(const Eigen::Vector3f& eye, const Eigen::Vector3f& target, int w, int h) {
  Camera c;
  c.eye = eye;
  c.target = target;
  c.up = Eigen::Vector3f(0.f, 1.f, 0.f);
  c.fov_deg = 60.f;
  c.width = w;
  c.height = h;
  return c;
}

// Distance along the view axis of the point at ray parameter t.
float axis_depth(const Camera& cam, const Eigen::Vector3f& dir, float t) { return t * dir.dot(cam.forward()); }

TEST(Rasterizer, SphereSilhouetteDepthAndNormalMatchAnalyticValues) {
  const float R = 0.5f, D = 2.f;
  const Mesh sphere = make_sphere(Eigen::Vector3f::Zero(), R, 256, 128);
  const Camera cam = look({0.f, 0.f, D}, Eigen::Vector3f::Zero(), 200, 200);
  const RasterFrame f = rasterize(sphere, cam);
  const float radius_px = std::tan(std::asin(R / D)) / kTan30 * 100.f;
  int checked_depth = 0;
  for (int y = 0; y < 200; ++y)
    for (int x = 0; x < 200; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * 200 + x;
      const float r = std::hypot(x + 0.5f - 100.f, y + 0.5f - 100.f);
      if (r < radius_px - 0.5f) {
        ASSERT_EQ(f.mask[i], 1) << x << "," << y;
      } else if (r > radius_px + 0.5f) {
        ASSERT_EQ(f.mask[i], 0) << x << "," << y;
        EXPECT_EQ(f.face_id[i], -1);
        EXPECT_EQ(f.depth[i], 0.f);
      }
      if (r < radius_px - 2.f) {
        // Analytic ray-sphere hit.
        const Eigen::Vector3f d = cam.ray(x + 0.5f, y + 0.5f);
        const float b = cam.eye.dot(d), c = cam.eye.squaredNorm() - R * R;
        const float t = -b - std::sqrt(b * b - c);
        const Eigen::Vector3f hit = cam.eye + t * d;
        EXPECT_NEAR(f.view_depth[i], axis_depth(cam, d, t), 1e-3f);
        EXPECT_NEAR(f.normal_z[i], (hit / R).dot(cam.backward()), 0.03f);
        EXPECT_GE(f.depth[i], 0.5f);
        EXPECT_LE(f.depth[i], 1.f);
        ++checked_depth;
      }
    }
  EXPECT_GT(checked_depth, 5000);
  // The reference's normalize_depth: a linear map of view depth with nearest -> 1, farthest -> 0.5.
  float near = 1e9f, far = 0.f;
  for (std::size_t i = 0; i < f.pixels(); ++i)
    if (f.mask[i]) near = std::min(near, f.view_depth[i]), far = std::max(far, f.view_depth[i]);
  EXPECT_NEAR(near, D - R, 1e-3f);
  for (std::size_t i = 0; i < f.pixels(); ++i)
    if (f.mask[i]) EXPECT_NEAR(f.depth[i], 0.5f + 0.5f * (far - f.view_depth[i]) / (far - near), 1e-5f);
}

TEST(Rasterizer, HeadOnCubeFaceIsAnExactSquareAtConstantDepth) {
  const Mesh box = make_box(Eigen::Vector3f::Constant(-0.5f), Eigen::Vector3f::Constant(0.5f));
  const Camera cam = look({0.f, 0.f, 3.f}, Eigen::Vector3f::Zero(), 200, 200);
  const RasterFrame f = rasterize(box, cam);
  const float half = 0.5f / 2.5f / kTan30 * 100.f;  // 34.64 px
  for (int y = 0; y < 200; ++y)
    for (int x = 0; x < 200; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * 200 + x;
      const float dx = std::abs(x + 0.5f - 100.f), dy = std::abs(y + 0.5f - 100.f);
      const bool inside = dx < half - 0.01f && dy < half - 0.01f;
      const bool outside = dx > half + 0.01f || dy > half + 0.01f;
      if (inside) {
        ASSERT_EQ(f.mask[i], 1);
        EXPECT_TRUE(f.face_id[i] == 2 || f.face_id[i] == 3) << f.face_id[i];  // the +z quad
        EXPECT_NEAR(f.normal_z[i], 1.f, 1e-6f);
        EXPECT_NEAR(f.view_depth[i], 2.5f, 1e-5f);
        EXPECT_EQ(f.depth[i], 1.f);  // a flat view: zero depth range maps to 1
      }
      if (outside) ASSERT_EQ(f.mask[i], 0);
    }
}

// Analytic ray / axis-aligned box entry (slab method); returns t or -1.
float ray_box(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float lo, float hi, int* axis) {
  float t0 = -1e30f, t1 = 1e30f;
  for (int k = 0; k < 3; ++k) {
    float a = (lo - o[k]) / d[k], b = (hi - o[k]) / d[k];
    if (a > b) std::swap(a, b);
    if (a > t0) t0 = a, *axis = k;
    t1 = std::min(t1, b);
  }
  return t0 <= t1 && t0 > 0.f ? t0 : -1.f;
}

TEST(Rasterizer, ObliqueCubeOcclusionDepthAndNormalsMatchRayCasting) {
  const Mesh box = make_box(Eigen::Vector3f::Constant(-0.5f), Eigen::Vector3f::Constant(0.5f));
  const Camera cam = orbit_camera({30, 60, 3.f}, CameraConfig(), 160);
  const RasterFrame f = rasterize(box, cam);
  int hits = 0;
  for (int y = 0; y < 160; ++y)
    for (int x = 0; x < 160; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * 160 + x;
      const Eigen::Vector3f d = cam.ray(x + 0.5f, y + 0.5f);
      int axis = -1;
      const float t = ray_box(cam.eye, d, -0.5f, 0.5f, &axis);
      if (t < 0.f) {
        // Allow the silhouette's pixel-centre ties; interior misses must be background.
        if (f.mask[i]) {
          int ignored;
          const float grown = ray_box(cam.eye, d, -0.51f, 0.51f, &ignored);
          EXPECT_GT(grown, 0.f) << x << "," << y;
        }
        continue;
      }
      int ignored;
      if (ray_box(cam.eye, d, -0.49f, 0.49f, &ignored) < 0.f) continue;  // silhouette band
      ASSERT_EQ(f.mask[i], 1) << x << "," << y;
      ++hits;
      EXPECT_NEAR(f.view_depth[i], axis_depth(cam, d, t), 1e-4f);
      // The visible face is front-facing and its normal is the slab axis the ray entered by.
      const Eigen::Vector3i& face = box.faces[f.face_id[i]];
      const Eigen::Vector3f n =
          (box.positions[face[1]] - box.positions[face[0]]).cross(box.positions[face[2]] - box.positions[face[0]]).normalized();
      EXPECT_NEAR(f.normal_z[i], n.dot(cam.backward()), 1e-5f);
      EXPECT_GT(f.normal_z[i], 0.f);
      const Eigen::Vector3f hit = cam.eye + t * d;
      if (std::abs(std::abs(hit[axis]) - 0.5f) < 1e-4f && (hit.cwiseAbs().array() < 0.49f).count() == 2)
        EXPECT_NEAR(std::abs(n[axis]), 1.f, 1e-5f);
    }
  EXPECT_GT(hits, 3000);
}

// Coverage count of each pixel when every triangle of `mesh` is rasterised on its own.
std::vector<int> coverage_counts(const Mesh& mesh, const Camera& cam) {
  std::vector<int> count(static_cast<std::size_t>(cam.width) * cam.height, 0);
  for (const auto& face : mesh.faces) {
    Mesh one;
    one.positions = mesh.positions;
    one.faces = {face};
    const RasterFrame f = rasterize(one, cam, RasterOptions{false, 1});
    for (std::size_t i = 0; i < f.pixels(); ++i) count[i] += f.mask[i];
  }
  return count;
}

TEST(Rasterizer, TopLeftRuleCoversEdgesThroughPixelCentresExactlyOnce) {
  // A head-on 16x16-quad plane whose vertices sit on pixel centres 8.5 + 3k: every vertical,
  // horizontal and diagonal edge runs through pixel centres, the worst case for a fill rule.
  const Camera cam = look({0.f, 0.f, 1.f}, Eigen::Vector3f::Zero(), 64, 64);
  auto world_x = [](float px) { return (px / 32.f - 1.f) * kTan30; };
  auto world_y = [](float py) { return (1.f - py / 32.f) * kTan30; };
  const Eigen::Vector3f corner(world_x(8.5f), world_y(56.5f), 0.f);
  const Eigen::Vector3f edge_u(world_x(56.5f) - world_x(8.5f), 0.f, 0.f);
  const Eigen::Vector3f edge_v(0.f, world_y(8.5f) - world_y(56.5f), 0.f);
  const Mesh plane = make_grid(corner, edge_u, edge_v, 16, 16);
  const std::vector<int> count = coverage_counts(plane, cam);
  const RasterFrame whole = rasterize(plane, cam);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      // Left / top boundary centres belong to the plane, right / bottom ones do not.
      const int expected = (x >= 8 && x <= 55 && y >= 8 && y <= 55) ? 1 : 0;
      const std::size_t i = static_cast<std::size_t>(y) * 64 + x;
      ASSERT_EQ(count[i], expected) << x << "," << y;
      ASSERT_EQ(whole.mask[i], expected) << x << "," << y;
    }
}

TEST(Rasterizer, JitteredObliquePlaneHasNoCracksOrOverlaps) {
  const Camera cam = orbit_camera({20, 70, 1.4f}, CameraConfig(), 96);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> jitter(-0.012f, 0.012f);
  const Eigen::Vector3f corner(-0.45f, 0.f, -0.35f), edge_u(0.9f, 0.1f, 0.f), edge_v(0.f, 0.55f, 0.6f);
  const Mesh plane = make_grid(corner, edge_u, edge_v, 24, 20, [&](int, int) {
    return Eigen::Vector2f(jitter(rng), jitter(rng));
  });
  const std::vector<int> count = coverage_counts(plane, cam);
  // The outline's vertices are not jittered: its projection is the convex quad of the corners.
  const Eigen::Vector3f q[4] = {corner, corner + edge_u, corner + edge_u + edge_v, corner + edge_v};
  Eigen::Vector2f p[4];
  for (int k = 0; k < 4; ++k) p[k] = cam.project(q[k]).head<2>();
  int inside_pixels = 0;
  for (int y = 0; y < 96; ++y)
    for (int x = 0; x < 96; ++x) {
      const Eigen::Vector2f c(x + 0.5f, y + 0.5f);
      float min_side = 1e9f, max_side = -1e9f;
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector2f e = p[(k + 1) % 4] - p[k], r = c - p[k];
        const float side = (e.x() * r.y() - e.y() * r.x()) / e.norm();  // signed distance in px
        min_side = std::min(min_side, side);
        max_side = std::max(max_side, side);
      }
      const bool inside = min_side > 0.01f || max_side < -0.01f;  // either orientation
      const bool outside = min_side < -0.01f && max_side > 0.01f;
      const std::size_t i = static_cast<std::size_t>(y) * 96 + x;
      ASSERT_LE(count[i], 1) << x << "," << y;
      if (inside) {
        ASSERT_EQ(count[i], 1) << x << "," << y;
        ++inside_pixels;
      }
      if (outside) ASSERT_EQ(count[i], 0) << x << "," << y;
    }
  EXPECT_GT(inside_pixels, 1500);
}

TEST(Rasterizer, NearerSurfaceWinsWhateverTheFaceOrder) {
  const Camera cam = look({0.f, 0.f, 2.f}, Eigen::Vector3f::Zero(), 64, 64);
  Mesh near_first = make_grid({-0.3f, -0.3f, 0.f}, {0.5f, 0.f, 0.f}, {0.f, 0.5f, 0.f}, 1, 1);
  const Mesh far_quad = make_grid({-0.1f, -0.1f, -0.5f}, {0.7f, 0.f, 0.f}, {0.f, 0.7f, 0.f}, 1, 1);
  Mesh a = near_first;  // faces 0, 1 near; 2, 3 far
  for (const auto& f : far_quad.faces) a.faces.push_back(f + Eigen::Vector3i::Constant(4));
  a.positions.insert(a.positions.end(), far_quad.positions.begin(), far_quad.positions.end());
  Mesh b = far_quad;  // faces 0, 1 far; 2, 3 near
  for (const auto& f : near_first.faces) b.faces.push_back(f + Eigen::Vector3i::Constant(4));
  b.positions.insert(b.positions.end(), near_first.positions.begin(), near_first.positions.end());
  a.uvs.clear(), a.uv_faces.clear(), b.uvs.clear(), b.uv_faces.clear();
  const RasterFrame fa = rasterize(a, cam), fb = rasterize(b, cam);
  int overlap = 0, far_only = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * 64 + x;
      const Eigen::Vector3f d = cam.ray(x + 0.5f, y + 0.5f);
      const Eigen::Vector3f at_near = cam.eye + d * (2.f / -d.z());
      const Eigen::Vector3f at_far = cam.eye + d * (2.5f / -d.z());
      const bool in_near = at_near.x() > -0.29f && at_near.x() < 0.19f && at_near.y() > -0.29f && at_near.y() < 0.19f;
      const bool in_far = at_far.x() > -0.09f && at_far.x() < 0.59f && at_far.y() > -0.09f && at_far.y() < 0.59f;
      if (in_near) {
        ++overlap;
        EXPECT_LT(fa.face_id[i], 2) << x << "," << y;
        EXPECT_GE(fb.face_id[i], 2) << x << "," << y;
        EXPECT_NEAR(fa.view_depth[i], 2.f, 1e-5f);
      } else if (in_far && !(at_near.x() > -0.31f && at_near.x() < 0.21f && at_near.y() > -0.31f && at_near.y() < 0.21f)) {
        ++far_only;
        EXPECT_GE(fa.face_id[i], 2);
        EXPECT_LT(fb.face_id[i], 2);
        EXPECT_NEAR(fb.view_depth[i], 2.5f, 1e-5f);
      }
    }
  EXPECT_GT(overlap, 100);
  EXPECT_GT(far_only, 20);
}

TEST(Rasterizer, UvAndBarycentricsArePerspectiveCorrect) {
  // A plane seen at a grazing angle, its UVs a known affine function of the 3-D position:
  // screen-space (affine) interpolation would be visibly wrong here.
  const Camera cam = look({0.f, 0.4f, 1.2f}, {0.f, 0.f, -0.5f}, 80, 80);
  auto uv_of = [](const Eigen::Vector3f& p) { return Eigen::Vector2f(0.8f * p.x() + 0.5f, 0.45f * p.z() + 0.6f); };
  const Mesh plane = make_grid({-0.6f, -0.1f, 0.8f}, {1.2f, 0.f, 0.f}, {0.f, 0.f, -2.f}, 3, 5, nullptr, uv_of);
  const RasterFrame f = rasterize(plane, cam);
  ASSERT_EQ(f.uv.size(), 2 * f.pixels());
  int checked = 0;
  float worst_affine = 0.f;
  for (std::size_t i = 0; i < f.pixels(); ++i) {
    if (!f.mask[i]) continue;
    const int x = static_cast<int>(i % 80), y = static_cast<int>(i / 80);
    const Eigen::Vector3f d = cam.ray(x + 0.5f, y + 0.5f);
    const Eigen::Vector3f hit = cam.eye + d * (f.view_depth[i] / d.dot(cam.forward()));
    EXPECT_NEAR(hit.y(), -0.1f, 1e-4f);  // the depth puts the point on the plane
    const Eigen::Vector2f expected = uv_of(hit);
    EXPECT_NEAR(f.uv[2 * i], expected.x(), 2e-4f);
    EXPECT_NEAR(f.uv[2 * i + 1], expected.y(), 2e-4f);
    // Barycentrics reproduce the point from the face's corners.
    const Eigen::Vector3i& face = plane.faces[f.face_id[i]];
    Eigen::Vector3f p = Eigen::Vector3f::Zero();
    float sum = 0.f;
    for (int k = 0; k < 3; ++k) {
      const float b = f.barycentric[3 * i + k];
      EXPECT_GE(b, 0.f);
      sum += b;
      p += b * plane.positions[face[k]];
    }
    EXPECT_NEAR(sum, 1.f, 1e-5f);
    EXPECT_NEAR((p - hit).norm(), 0.f, 2e-4f);
    // What affine interpolation would give: UV at the pixel from screen-space weights.
    Eigen::Vector2f s[3];
    for (int k = 0; k < 3; ++k) s[k] = cam.project(plane.positions[face[k]]).head<2>();
    const Eigen::Vector2f c(x + 0.5f, y + 0.5f);
    const float area = (s[1] - s[0]).x() * (s[2] - s[0]).y() - (s[1] - s[0]).y() * (s[2] - s[0]).x();
    const float l1 = ((c - s[0]).x() * (s[2] - s[0]).y() - (c - s[0]).y() * (s[2] - s[0]).x()) / area;
    const float l2 = ((s[1] - s[0]).x() * (c - s[0]).y() - (s[1] - s[0]).y() * (c - s[0]).x()) / area;
    const Eigen::Vector2f affine = (1 - l1 - l2) * plane.uvs[face[0]] + l1 * plane.uvs[face[1]] + l2 * plane.uvs[face[2]];
    worst_affine = std::max(worst_affine, (affine - expected).norm());
    ++checked;
  }
  EXPECT_GT(checked, 1000);
  EXPECT_GT(worst_affine, 5e-3f);  // the scene does distinguish the two
}

TEST(Rasterizer, TriangleReachingBehindTheEyeIsClippedNotDropped) {
  // A huge floor triangle around and behind the camera: only its part in front is drawn.
  const Camera cam = look({0.f, 0.f, 1.f}, {0.f, 0.f, 0.f}, 64, 64);
  Mesh floor;
  floor.positions = {{-10.f, -0.3f, -10.f}, {10.f, -0.3f, -10.f}, {0.f, -0.3f, 10.f}};
  floor.faces = {{0, 1, 2}};
  const RasterFrame f = rasterize(floor, cam);
  int covered = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * 64 + x;
      const Eigen::Vector3f d = cam.ray(x + 0.5f, y + 0.5f);
      if (d.y() >= -1e-3f) {
        EXPECT_EQ(f.mask[i], 0) << x << "," << y;  // at or above the horizon
        continue;
      }
      const float t = (-0.3f - cam.eye.y()) / d.y();
      const Eigen::Vector3f hit = cam.eye + t * d;
      // Inside the triangle by a margin (its edges: z = -10 and the two slanted ones).
      const bool inside = hit.z() > -9.9f && std::abs(hit.x()) < (10.f - hit.z()) / 2.f - 0.1f;
      if (!inside) continue;
      ASSERT_EQ(f.mask[i], 1) << x << "," << y;
      ++covered;
      EXPECT_NEAR(f.view_depth[i], axis_depth(cam, d, t), 1e-3f * axis_depth(cam, d, t));
      EXPECT_TRUE(std::isfinite(f.uv.empty() ? 0.f : f.uv[2 * i]));
    }
  EXPECT_GT(covered, 1000);
  EXPECT_TRUE(f.uv.empty());  // no UVs on this mesh
}

TEST(Rasterizer, BackFacesRenderWithNegativeNormalUnlessCulled) {
  const Camera cam = look({0.f, 0.f, 2.f}, Eigen::Vector3f::Zero(), 32, 32);
  Mesh tri;
  tri.positions = {{-0.5f, -0.5f, 0.f}, {0.f, 0.5f, 0.f}, {0.5f, -0.5f, 0.f}};  // clockwise from +z
  tri.faces = {{0, 1, 2}};
  const RasterFrame f = rasterize(tri, cam);
  const std::size_t centre = 16 * 32 + 16;
  ASSERT_EQ(f.mask[centre], 1);
  EXPECT_NEAR(f.normal_z[centre], -1.f, 1e-6f);
  const RasterFrame culled = rasterize(tri, cam, RasterOptions{true, 0});
  EXPECT_EQ(object_pixel_count(culled), 0u);
  // A closed box looks the same with and without culling.
  const Mesh box = make_box(Eigen::Vector3f::Constant(-0.3f), Eigen::Vector3f::Constant(0.3f));
  const Camera oblique = orbit_camera({200, 75, 1.5f}, CameraConfig(), 48);
  EXPECT_EQ(rasterize(box, oblique).face_id, rasterize(box, oblique, RasterOptions{true, 0}).face_id);
}

TEST(Rasterizer, ThreadCountDoesNotChangeTheResult) {
  const Mesh sphere = make_sphere(Eigen::Vector3f(0.f, 0.25f, 0.f), 0.45f, 64, 32);
  const Camera cam = orbit_camera({45, 60, 1.5f}, CameraConfig(), 150);
  const RasterFrame one = rasterize(sphere, cam, RasterOptions{false, 1});
  const RasterFrame many = rasterize(sphere, cam, RasterOptions{false, 5});
  EXPECT_EQ(one.face_id, many.face_id);
  EXPECT_EQ(one.barycentric, many.barycentric);
  EXPECT_EQ(one.uv, many.uv);
  EXPECT_EQ(one.depth, many.depth);
  EXPECT_EQ(one.view_depth, many.view_depth);
  EXPECT_EQ(one.normal_z, many.normal_z);
  EXPECT_EQ(one.mask, many.mask);
  EXPECT_GT(object_pixel_count(one), 1000u);
}

TEST(Rasterizer, ReusedFrameGivesTheSameResultAsAFreshOne) {
  const Mesh sphere = make_sphere(Eigen::Vector3f(0.f, 0.25f, 0.f), 0.45f, 48, 24);
  const Mesh box = make_box(Eigen::Vector3f::Constant(-0.2f), Eigen::Vector3f::Constant(0.5f));  // no UVs
  const Camera a = orbit_camera({45, 60, 1.5f}, CameraConfig(), 120);
  const Camera b = orbit_camera({200, 100, 1.2f}, CameraConfig(), 120);
  RasterFrame reused = rasterize(box, b);  // a different picture in the same buffers
  rasterize_into(sphere, a, reused);
  const RasterFrame fresh = rasterize(sphere, a);
  EXPECT_EQ(reused.face_id, fresh.face_id);
  EXPECT_EQ(reused.barycentric, fresh.barycentric);
  EXPECT_EQ(reused.uv, fresh.uv);
  EXPECT_EQ(reused.depth, fresh.depth);
  EXPECT_EQ(reused.view_depth, fresh.view_depth);
  EXPECT_EQ(reused.normal_z, fresh.normal_z);
  EXPECT_EQ(reused.mask, fresh.mask);
  rasterize_into(box, b, reused);  // and back to a mesh without UVs
  EXPECT_TRUE(reused.uv.empty());
  EXPECT_EQ(reused.face_id, rasterize(box, b).face_id);
}

TEST(Rasterizer, OutOfFrameMeshGivesEmptyFrameAndACallerError) {
  const Mesh sphere = make_sphere(Eigen::Vector3f(0.f, 0.f, 5.f), 0.3f, 16, 8);  // behind the camera
  const Camera cam = look({0.f, 0.f, 2.f}, Eigen::Vector3f::Zero(), 32, 32);
  const RasterFrame f = rasterize(sphere, cam);
  EXPECT_EQ(object_pixel_count(f), 0u);
  for (float d : f.depth) ASSERT_EQ(d, 0.f);
  EXPECT_THROW(require_object_in_frame(f, "view 0,60,1.5"), Error);
  try {
    require_object_in_frame(f, "view 0,60,1.5");
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("out of frame"), std::string::npos);
  }
}

TEST(Rasterizer, BadMeshesAndCamerasAreErrors) {
  const Camera cam = look({0.f, 0.f, 2.f}, Eigen::Vector3f::Zero(), 16, 16);
  Mesh m;
  m.positions = {{0.f, 0.f, 0.f}, {1.f, 0.f, 0.f}, {0.f, 1.f, 0.f}};
  m.faces = {{0, 1, 3}};
  EXPECT_THROW(rasterize(m, cam), Error);
  m.faces = {{0, 1, -1}};
  EXPECT_THROW(rasterize(m, cam), Error);
  m.faces = {{0, 1, 2}};
  m.positions[1].x() = NAN;
  EXPECT_THROW(rasterize(m, cam), Error);
  m.positions[1].x() = 1.f;
  m.uvs = {{0.f, 0.f}};
  m.uv_faces = {{0, 0, 7}};
  EXPECT_THROW(rasterize(m, cam), Error);
  m.uvs.clear();
  m.uv_faces.clear();
  Camera zero = cam;
  zero.width = 0;
  EXPECT_THROW(rasterize(m, zero), Error);
  EXPECT_NO_THROW(rasterize(Mesh(), cam));  // nothing to draw is not an error here
}

}  // namespace
}  // namespace texture
