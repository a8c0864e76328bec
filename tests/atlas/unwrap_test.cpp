// Invariants of the UV unwrap (issue 4) on procedural meshes that exercise the real-world mess
// (several parts, holes, non-manifold edges and vertices, degenerate, duplicated and very thin
// faces) and on a few of Debian's CGAL meshes. The atlas metrics come from measure_atlas,
// which tests/atlas/unwrap_cli_test.cpp checks against the independent tests/tools/atlas_check.py.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>

#include <Eigen/Geometry>

#include "atlas/atlas_stats.h"
#include "atlas/lscm.h"
#include "atlas/pack.h"
#include "atlas/unwrap.h"
#include "core/error.h"
#include "io/mesh_io.h"
#include "support/test_support.h"

namespace texture {
namespace {

constexpr double kPi = 3.14159265358979323846;

Mesh uv_sphere(int rings, int segments, Eigen::Vector3f centre = Eigen::Vector3f::Zero(), float radius = 1.f) {
  Mesh m;
  m.positions.push_back(centre + Eigen::Vector3f(0, radius, 0));
  for (int r = 1; r < rings; ++r) {
    const double t = kPi * r / rings;
    for (int s = 0; s < segments; ++s) {
      const double p = 2 * kPi * s / segments;
      m.positions.push_back(centre + radius * Eigen::Vector3f(std::sin(t) * std::cos(p), std::cos(t),
                                                              -std::sin(t) * std::sin(p)));
    }
  }
  m.positions.push_back(centre + Eigen::Vector3f(0, -radius, 0));
  const int south = static_cast<int>(m.positions.size()) - 1;
  auto ring = [&](int r, int s) { return 1 + (r - 1) * segments + (s % segments); };
  for (int s = 0; s < segments; ++s) m.faces.emplace_back(0, ring(1, s), ring(1, s + 1));
  for (int r = 1; r + 1 < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      m.faces.emplace_back(ring(r, s), ring(r + 1, s), ring(r + 1, s + 1));
      m.faces.emplace_back(ring(r, s), ring(r + 1, s + 1), ring(r, s + 1));
    }
  for (int s = 0; s < segments; ++s) m.faces.emplace_back(south, ring(rings - 1, s + 1), ring(rings - 1, s));
  return m;
}

Mesh torus(int major, int minor, float big = 1.f, float small = 0.35f) {
  Mesh m;
  for (int i = 0; i < major; ++i)
    for (int j = 0; j < minor; ++j) {
      const double u = 2 * kPi * i / major, v = 2 * kPi * j / minor;
      m.positions.emplace_back((big + small * std::cos(v)) * std::cos(u), small * std::sin(v),
                               (big + small * std::cos(v)) * std::sin(u));
    }
  auto id = [&](int i, int j) { return (i % major) * minor + (j % minor); };
  for (int i = 0; i < major; ++i)
    for (int j = 0; j < minor; ++j) {
      m.faces.emplace_back(id(i, j), id(i, j + 1), id(i + 1, j + 1));
      m.faces.emplace_back(id(i, j), id(i + 1, j + 1), id(i + 1, j));
    }
  return m;
}

// A cube of n x n quads per side, welded, with the middle quads of the top side removed.
Mesh cube_with_hole(int n) {
  Mesh m;
  std::map<std::array<int, 3>, int> index;
  auto vertex = [&](int x, int y, int z) {
    const std::array<int, 3> key{x, y, z};
    auto it = index.find(key);
    if (it != index.end()) return it->second;
    m.positions.emplace_back(float(x) / n - 0.5f, float(y) / n - 0.5f, float(z) / n - 0.5f);
    return index[key] = static_cast<int>(m.positions.size()) - 1;
  };
  // Each side: an axis, a sign, and two in-plane axes ordered for an outward normal.
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side)
      for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b) {
          if (axis == 1 && side == 1 && a >= n / 3 && a < n - n / 3 && b >= n / 3 && b < n - n / 3) continue;
          const int u = (axis + 1) % 3, v = (axis + 2) % 3;
          auto at = [&](int da, int db) {
            std::array<int, 3> p{};
            p[axis] = side * n, p[u] = a + da, p[v] = b + db;
            return vertex(p[0], p[1], p[2]);
          };
          const int q[4] = {at(0, 0), at(1, 0), at(1, 1), at(0, 1)};
          if (side == 1) {
            m.faces.emplace_back(q[0], q[1], q[2]);
            m.faces.emplace_back(q[0], q[2], q[3]);
          } else {
            m.faces.emplace_back(q[0], q[2], q[1]);
            m.faces.emplace_back(q[0], q[3], q[2]);
          }
        }
  return m;
}

Mesh append(Mesh a, const Mesh& b) {
  const int base = static_cast<int>(a.positions.size());
  a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
  for (const auto& f : b.faces) a.faces.push_back(f.array() + base);
  return a;
}

// Two fans of triangles that share a single vertex (a bow-tie), plus a fin: three faces on one
// edge (non-manifold edge), a duplicated face, a degenerate face and a needle-thin triangle.
Mesh messy_mesh() {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}, {0, 1, 0},
                 {0.5f, 0.5f, 1}, {2, 0, 0}, {2, 1e-5f, 0}, {3, 0, 0}};
  m.faces = {{0, 1, 2}, {0, 2, 5}, {0, 3, 4},  // bow-tie at vertex 0
             {1, 2, 6},                         // fin: edge 1-2 now has three faces
             {0, 1, 2},                         // duplicate
             {3, 3, 4},                         // repeated index
             {7, 8, 9},                         // needle
             {1, 7, 9}};
  return m;
}

// The invariants, checked independently of the unwrapper's own bookkeeping.
void expect_valid_atlas(const Mesh& before, const Mesh& after, int resolution = 1024) {
  ASSERT_EQ(after.positions.size(), before.positions.size());
  ASSERT_EQ(after.faces.size(), before.faces.size());
  for (size_t f = 0; f < before.faces.size(); ++f) ASSERT_EQ(after.faces[f], before.faces[f]) << "face " << f;
  ASSERT_TRUE(after.has_uvs());
  for (const auto& t : after.uv_faces)
    for (int k = 0; k < 3; ++k) {
      ASSERT_GE(t[k], 0);
      ASSERT_LT(t[k], static_cast<int>(after.uvs.size()));
      const Eigen::Vector2f& p = after.uvs[t[k]];
      ASSERT_TRUE(std::isfinite(p.x()) && std::isfinite(p.y()));
      EXPECT_GE(p.x(), 0.f);
      EXPECT_LE(p.x(), 1.f);
      EXPECT_GE(p.y(), 0.f);
      EXPECT_LE(p.y(), 1.f);
    }
  const UnwrapStats s = atlas::measure_atlas(after, resolution);
  EXPECT_EQ(s.flipped_faces, 0);
  EXPECT_LE(s.overlap, 0.001);
  EXPECT_LE(s.stretch_l2, 1.2);
  EXPECT_GT(s.utilization, 0.0);
  EXPECT_DOUBLE_EQ(atlas::uv_out_of_range(after), 0.0);
}

TEST(Unwrap, SphereIsValidWithLowStretch) {
  const Mesh before = uv_sphere(24, 48);
  Mesh m = before;
  const UnwrapStats s = unwrap(m);
  expect_valid_atlas(before, m);
  // A sphere cannot be one chart; a handful suffice at the stretch bound.
  EXPECT_GE(s.charts, 2);
  EXPECT_LE(s.charts, 40);
  EXPECT_LE(s.stretch_l2, 1.1);
  EXPECT_GE(s.utilization, 0.45);
}

TEST(Unwrap, TorusIsValid) {
  const Mesh before = torus(48, 16);
  Mesh m = before;
  const UnwrapStats s = unwrap(m);
  expect_valid_atlas(before, m);
  EXPECT_GE(s.charts, 2);  // a torus is not a disk
}

TEST(Unwrap, CubeWithHoleIsNearlyIsometric) {
  const Mesh before = cube_with_hole(9);
  Mesh m = before;
  const UnwrapStats s = unwrap(m);
  expect_valid_atlas(before, m);
  // Flat sides unfold without distortion: every chart is developable.
  EXPECT_LT(s.stretch_l2, 1.01);
}

TEST(Unwrap, TwoDisjointPartsGetSeparateCharts) {
  const Mesh before = append(uv_sphere(12, 24), uv_sphere(12, 24, Eigen::Vector3f(3, 0, 0), 0.5f));
  Mesh m = before;
  const UnwrapStats s = unwrap(m);
  expect_valid_atlas(before, m);
  // One texel density for the whole atlas: the small sphere gets a quarter of the big one's
  // UV area (it has a quarter of its 3D area).
  double area[2] = {0, 0};
  const size_t half = before.faces.size() / 2;
  for (size_t f = 0; f < m.faces.size(); ++f) {
    const Eigen::Vector2f a = m.uvs[m.uv_faces[f][0]], b = m.uvs[m.uv_faces[f][1]], c = m.uvs[m.uv_faces[f][2]];
    area[f < half] += 0.5 * std::abs((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
  }
  EXPECT_NEAR(area[0] / area[1], 0.25, 0.03);
  EXPECT_GE(s.charts, 4);
}

TEST(Unwrap, MessyNonManifoldMeshDoesNotCrash) {
  const Mesh before = messy_mesh();
  Mesh m = before;
  const UnwrapStats s = unwrap(m);
  expect_valid_atlas(before, m);
  EXPECT_GE(s.charts, 2);
  // The bow-tie's shared vertex is split: the two fans must not share a UV vertex.
  EXPECT_NE(m.uv_faces[0][0], m.uv_faces[2][0]);
}

TEST(Unwrap, IsDeterministicWhateverTheThreadCount) {
  const Mesh before = append(torus(32, 12), uv_sphere(10, 20, Eigen::Vector3f(3, 0, 0)));
  Mesh a = before, b = before, c = before;
  UnwrapOptions one;
  one.threads = 1;
  UnwrapOptions two;
  two.threads = 2;
  unwrap(a, one);
  unwrap(b, two);
  unwrap(c, two);
  ASSERT_EQ(a.uvs.size(), b.uvs.size());
  EXPECT_EQ(a.uvs, b.uvs);
  EXPECT_EQ(a.uv_faces, b.uv_faces);
  EXPECT_EQ(b.uvs, c.uvs);
}

TEST(Unwrap, HonoursResolutionAndGutter) {
  const Mesh before = uv_sphere(16, 32);
  for (int gutter : {0, 2, 8}) {
    Mesh m = before;
    UnwrapOptions o;
    o.resolution = 256;
    o.gutter = gutter;
    unwrap(m, o);
    expect_valid_atlas(before, m, 256);
  }
}

TEST(Unwrap, KeepsTheMeshsOwnUvsUnlessAsked) {
  Mesh m = uv_sphere(8, 16);
  unwrap(m);
  const auto own = m.uvs;
  bool kept = false;
  ensure_uvs(m, {}, false, &kept);
  EXPECT_TRUE(kept);
  EXPECT_EQ(m.uvs, own);
  for (auto& p : m.uvs) p *= 0.5f;  // a different atlas: re-unwrapping must replace it
  ensure_uvs(m, {}, true, &kept);
  EXPECT_FALSE(kept);
  EXPECT_EQ(m.uvs, own);  // deterministic: the same atlas again
}

TEST(Unwrap, RejectsBadInput) {
  Mesh empty;
  EXPECT_THROW(unwrap(empty), Error);
  Mesh out_of_range = uv_sphere(6, 8);
  out_of_range.faces[3][1] = 1000;
  EXPECT_THROW(unwrap(out_of_range), Error);
  Mesh negative = uv_sphere(6, 8);
  negative.faces[0][0] = -1;
  EXPECT_THROW(unwrap(negative), Error);
  Mesh nan = uv_sphere(6, 8);
  nan.positions[5].x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(unwrap(nan), Error);
  Mesh ok = uv_sphere(6, 8);
  UnwrapOptions bad;
  bad.resolution = 0;
  EXPECT_THROW(unwrap(ok, bad), Error);
  bad = {};
  bad.gutter = -1;
  EXPECT_THROW(unwrap(ok, bad), Error);
}

TEST(Unwrap, AllDegenerateFacesStillGetUvs) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  m.faces = {{0, 1, 2}, {0, 0, 1}};
  unwrap(m);
  ASSERT_TRUE(m.has_uvs());
  for (const auto& t : m.uv_faces)
    for (int k = 0; k < 3; ++k) EXPECT_TRUE(m.uvs[t[k]].x() >= 0 && m.uvs[t[k]].x() <= 1);
}

TEST(Lscm, FlattensAPlanarPatchIsometrically) {
  atlas::ChartMesh chart;
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 5; ++x) chart.positions.emplace_back(x * 0.3, y * 0.2 + 0.05 * x, 0.1 * x);  // a tilted plane
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 4; ++x) {
      const int a = y * 5 + x;
      chart.triangles.emplace_back(a, a + 1, a + 6);
      chart.triangles.emplace_back(a, a + 6, a + 5);
    }
  std::vector<Eigen::Vector2d> uv;
  ASSERT_TRUE(atlas::lscm_flatten(chart, &uv));
  const atlas::ChartDistortion d = atlas::measure_chart(chart, uv);
  EXPECT_EQ(d.flipped, 0);
  EXPECT_NEAR(d.stretch_l2, 1.0, 1e-6);
  // Isometric: every edge keeps its 3D length (LSCM pins two vertices at their 3D distance).
  for (const auto& t : chart.triangles)
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR((uv[t[k]] - uv[t[(k + 1) % 3]]).norm(),
                  (chart.positions[t[k]] - chart.positions[t[(k + 1) % 3]]).norm(), 1e-6);
  EXPECT_FALSE(atlas::border_self_intersects(chart, uv));
}

TEST(Lscm, DetectsACrossingBorder) {
  // A flat strip whose UVs are swapped at one end so that two border edges cross.
  atlas::ChartMesh chart;
  chart.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}, {1, 1, 0}, {2, 1, 0}};
  chart.triangles = {{0, 1, 4}, {0, 4, 3}, {1, 2, 5}, {1, 5, 4}};
  std::vector<Eigen::Vector2d> uv = {{0, 0}, {1, 0}, {2, 1}, {0, 1}, {1, 1}, {2, 0}};
  EXPECT_TRUE(atlas::border_self_intersects(chart, uv));
}

TEST(Pack, MinimumAreaBoxOfARotatedRectangleIsItsSide) {
  const double angle = 0.4;
  std::vector<Eigen::Vector2d> pts;
  for (auto [x, y] : {std::pair{0.0, 0.0}, {3.0, 0.0}, {3.0, 1.0}, {0.0, 1.0}, {1.5, 0.5}})
    pts.emplace_back(std::cos(angle) * x - std::sin(angle) * y, std::sin(angle) * x + std::cos(angle) * y);
  const double a = atlas::min_area_box_angle(pts);
  // Turning by `a` makes the rectangle axis-aligned: a multiple of 90 degrees from -angle.
  const double r = std::remainder(a + angle, kPi / 2);
  EXPECT_NEAR(r, 0.0, 1e-9);
}

TEST(Pack, ChartsKeepTheGutterApart) {
  // Twenty unit squares: after packing, texel footprints must be at least `gutter` apart.
  std::vector<atlas::PackChart> charts(20);
  for (auto& c : charts) {
    c.points = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    c.triangles = {{0, 1, 2}, {0, 2, 3}};
  }
  const int res = 128, gutter = 3;
  const atlas::PackResult r = atlas::pack_charts(charts, res, gutter);
  EXPECT_EQ(r.gutter, gutter);
  std::vector<Eigen::AlignedBox2d> boxes;
  for (const auto& c : charts) {
    Eigen::AlignedBox2d box;
    for (const auto& p : c.points) {
      EXPECT_GE(p.minCoeff(), 0.0);
      EXPECT_LE(p.maxCoeff(), 1.0);
      box.extend(p * res);
    }
    boxes.push_back(box);
  }
  for (size_t i = 0; i < boxes.size(); ++i)
    for (size_t j = i + 1; j < boxes.size(); ++j) {
      // Texel footprints: [floor(min), floor(max)]; the gap between them in texels.
      const Eigen::Vector2d lo_i = boxes[i].min().array().floor(), hi_i = boxes[i].max().array().floor();
      const Eigen::Vector2d lo_j = boxes[j].min().array().floor(), hi_j = boxes[j].max().array().floor();
      const double gap_x = std::max(lo_j.x() - hi_i.x(), lo_i.x() - hi_j.x()) - 1;
      const double gap_y = std::max(lo_j.y() - hi_i.y(), lo_i.y() - hi_j.y()) - 1;
      EXPECT_GE(std::max(gap_x, gap_y), gutter) << i << " " << j;
    }
}

// A few real meshes: the invariants, and a sanity floor on utilisation (the targets
// are medians over the whole set, measured by the benchmark in docs/ATLAS.md).
class CgalUnwrap : public ::testing::TestWithParam<const char*> {};

TEST_P(CgalUnwrap, IsValid) {
  const auto dir = test::cgal_meshes_dir();
  TEXTURE_REQUIRE(!dir.empty(), "libcgal-demo data");
  const Mesh before = load_mesh((dir / (std::string(GetParam()) + ".off")).string());
  Mesh m = before;
  const UnwrapStats s = unwrap(m);
  expect_valid_atlas(before, m);
  EXPECT_GE(s.utilization, 0.40);
  EXPECT_LE(s.stretch_l2, 1.05);
}

INSTANTIATE_TEST_SUITE_P(Meshes, CgalUnwrap, ::testing::Values("nefertiti", "elephant", "knot1"));

}  // namespace
}  // namespace texture
