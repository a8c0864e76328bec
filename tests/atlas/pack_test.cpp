// The atlas packer of issue 19 (atlas/pack.h): footprints rasterised from the chart border,
// the free-square search and the four quarter turns. Checked here independently of the
// packer's own rasterisation: every chart's triangles are rasterised again in the final atlas
// (separating-axis test per texel) and the charts must stay `gutter` texels apart.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "atlas/atlas_stats.h"
#include "atlas/pack.h"
#include "atlas/unwrap.h"

namespace texture {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Texels whose square the triangle touches (shrunk by a hair, so that charts which merely
// share an edge of a texel square do not count as touching it).
void touched_texels(const Eigen::Vector2d v[3], int res, const std::function<void(int, int)>& visit) {
  constexpr double kShrink = 1e-6;
  const double minx = std::min({v[0].x(), v[1].x(), v[2].x()}), maxx = std::max({v[0].x(), v[1].x(), v[2].x()});
  const double miny = std::min({v[0].y(), v[1].y(), v[2].y()}), maxy = std::max({v[0].y(), v[1].y(), v[2].y()});
  for (int j = std::max(0, static_cast<int>(std::floor(miny))); j <= std::min(res - 1, static_cast<int>(maxy)); ++j)
    for (int i = std::max(0, static_cast<int>(std::floor(minx))); i <= std::min(res - 1, static_cast<int>(maxx)); ++i) {
      if (i + 1 - kShrink < minx || i + kShrink > maxx || j + 1 - kShrink < miny || j + kShrink > maxy) continue;
      bool separated = false;
      for (int e = 0; e < 3 && !separated; ++e) {
        const Eigen::Vector2d d = v[(e + 1) % 3] - v[e], n(-d.y(), d.x());
        double lo = INFINITY, hi = -INFINITY;
        for (int k = 0; k < 3; ++k) lo = std::min(lo, n.dot(v[k])), hi = std::max(hi, n.dot(v[k]));
        const double c = n.x() * (i + 0.5) + n.y() * (j + 0.5);
        const double r = (0.5 - kShrink) * (std::abs(n.x()) + std::abs(n.y()));
        separated = c + r < lo || c - r > hi;
      }
      if (!separated) visit(i, j);
    }
}

// The packed charts' texels (chart number per texel, -1 free, -2 where two charts meet), and
// the check that no two charts come closer than `gutter` texels (Chebyshev distance) and every
// UV lies in [0, 1].
void expect_apart(const std::vector<atlas::PackChart>& charts, int res, int gutter) {
  std::vector<int> owner(static_cast<size_t>(res) * res, -1);
  int shared = 0;
  for (size_t c = 0; c < charts.size(); ++c) {
    for (const auto& p : charts[c].points) {
      ASSERT_GE(p.minCoeff(), 0.0);
      ASSERT_LE(p.maxCoeff(), 1.0);
    }
    for (const auto& t : charts[c].triangles) {
      const Eigen::Vector2d v[3] = {charts[c].points[t[0]] * res, charts[c].points[t[1]] * res,
                                    charts[c].points[t[2]] * res};
      touched_texels(v, res, [&](int i, int j) {
        int& o = owner[static_cast<size_t>(j) * res + i];
        if (o >= 0 && o != static_cast<int>(c)) ++shared;
        o = static_cast<int>(c);
      });
    }
  }
  EXPECT_EQ(shared, 0) << "texels touched by two charts";
  int close = 0;
  for (int j = 0; j < res; ++j)
    for (int i = 0; i < res; ++i) {
      const int a = owner[static_cast<size_t>(j) * res + i];
      if (a < 0) continue;
      for (int dj = -gutter; dj <= gutter; ++dj)
        for (int di = -gutter; di <= gutter; ++di) {
          const int x = i + di, y = j + dj;
          if (x < 0 || y < 0 || x >= res || y >= res) continue;
          const int b = owner[static_cast<size_t>(y) * res + x];
          close += b >= 0 && b != a;
        }
    }
  EXPECT_EQ(close, 0) << "texel pairs of different charts closer than the gutter";
}

// A right triangle with legs a, b, cut into n^2 small triangles (a dense chart: the packer must
// not depend on how finely it is triangulated).
atlas::PackChart right_triangle(double a, double b, int n) {
  atlas::PackChart c;
  auto id = [&](int i, int j) { return j * (n + 1) - j * (j - 1) / 2 + i; };  // i + j <= n
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i + j <= n; ++i) c.points.emplace_back(a * i / n, b * j / n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i + j < n; ++i) {
      c.triangles.emplace_back(id(i, j), id(i + 1, j), id(i, j + 1));
      if (i + j + 1 < n) c.triangles.emplace_back(id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
    }
  return c;
}

// An annulus (a chart with a hole: its border is two loops), `segments` around, `rings` across.
atlas::PackChart annulus(double inner, double outer, int segments, int rings) {
  atlas::PackChart c;
  for (int r = 0; r <= rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const double radius = inner + (outer - inner) * r / rings, angle = 2 * kPi * s / segments;
      c.points.emplace_back(radius * std::cos(angle), radius * std::sin(angle));
    }
  auto id = [&](int r, int s) { return r * segments + s % segments; };
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      c.triangles.emplace_back(id(r, s), id(r, s + 1), id(r + 1, s + 1));
      c.triangles.emplace_back(id(r, s), id(r + 1, s + 1), id(r + 1, s));
    }
  return c;
}

// An L: a 3 x 3 grid of unit squares without the top right four, each square two triangles.
atlas::PackChart ell(double size) {
  atlas::PackChart c;
  for (int j = 0; j <= 3; ++j)
    for (int i = 0; i <= 3; ++i) c.points.emplace_back(size * i / 3, size * j / 3);
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) {
      if (i >= 1 && j >= 1) continue;
      const int a = j * 4 + i, b = a + 1, d = a + 4, e = a + 5;
      c.triangles.emplace_back(a, b, e);
      c.triangles.emplace_back(a, e, d);
    }
  return c;
}

// A bumpy sphere (not one developable chart), rings x segments quads.
Mesh bumpy_sphere(int rings, int segments) {
  Mesh m;
  for (int r = 0; r <= rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const double th = kPi * r / rings, ph = 2 * kPi * s / segments;
      const double radius = 1.0 + 0.03 * std::sin(7 * th) * std::cos(5 * ph);
      m.positions.emplace_back(static_cast<float>(radius * std::sin(th) * std::cos(ph)),
                               static_cast<float>(radius * std::cos(th)),
                               static_cast<float>(radius * std::sin(th) * std::sin(ph)));
    }
  auto id = [&](int r, int s) { return r * segments + (s % segments); };
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const int a = id(r, s), b = id(r, s + 1), c = id(r + 1, s), d = id(r + 1, s + 1);
      if (r > 0) m.faces.emplace_back(a, b, c);
      if (r + 1 < rings) m.faces.emplace_back(b, d, c);
    }
  return m;
}

TEST(PackFootprint, DenseChartsWithHolesKeepTheGutterAndNeverOverlap) {
  // Charts of every kind the border rasterisation must get right: dense fans of tiny triangles,
  // holes (two border loops), concave outlines, and a mirrored chart (triangles turning the
  // other way) plus one folded chart (mixed orientations: rasterised triangle by triangle).
  std::vector<atlas::PackChart> charts;
  for (int k = 0; k < 40; ++k) {
    charts.push_back(right_triangle(1.0 + 0.05 * k, 0.6 + 0.03 * k, 12));
    charts.push_back(annulus(0.3 + 0.01 * k, 0.8 + 0.02 * k, 24, 3));
    charts.push_back(ell(0.7 + 0.02 * k));
  }
  atlas::PackChart mirrored = ell(1.5);
  for (auto& p : mirrored.points) p.x() = -p.x();
  charts.push_back(mirrored);
  atlas::PackChart folded = right_triangle(1.2, 1.2, 2);
  folded.points.push_back({1.5, 1.5});
  folded.triangles.emplace_back(2, 1, static_cast<int>(folded.points.size()) - 1);  // turns the other way
  charts.push_back(folded);
  const int res = 256;
  for (int gutter : {0, 2, 4}) {
    std::vector<atlas::PackChart> packed = charts;
    const atlas::PackResult r = atlas::pack_charts(packed, res, gutter);
    EXPECT_EQ(r.gutter, gutter);
    SCOPED_TRACE(gutter);
    expect_apart(packed, res, gutter);
  }
}

TEST(PackFootprint, HalfTurnsNestRightTriangles) {
  // Equal right triangles fill twice their area as pairs turned half a turn against each other
  // (hypotenuse to hypotenuse); in 0 and 90 degree turns alone (the packer before issue 19) two
  // of them never share a bounding box and the atlas stays below half full.
  std::vector<atlas::PackChart> charts;
  for (int k = 0; k < 60; ++k) charts.push_back(right_triangle(1.0, 1.0, 4));
  const int res = 256, gutter = 2;
  atlas::pack_charts(charts, res, gutter);
  expect_apart(charts, res, gutter);
  Mesh m;  // the atlas as a mesh, to measure it the way atlas_check.py does
  for (const auto& c : charts) {
    const int base = static_cast<int>(m.uvs.size());
    for (const auto& p : c.points) {
      m.positions.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.f);
      m.uvs.push_back(p.cast<float>());
    }
    for (const auto& t : c.triangles) {
      m.faces.emplace_back(t.array() + base);
      m.uv_faces.emplace_back(t.array() + base);
    }
  }
  const UnwrapStats s = atlas::measure_atlas(m, res);
  EXPECT_EQ(s.overlap, 0.0);
  EXPECT_GE(s.utilization, 0.50);  // 0.545 in four turns, 0.398 in two (the packer before)
}

TEST(PackFootprint, DoesNotDependOnHowFinelyAChartIsTriangulated) {
  // The same outlines triangulated 2 x 2 and 32 x 32: the footprints, hence the placements and
  // the common scale, are the same (the border is the same).
  std::vector<atlas::PackChart> coarse, fine;
  for (int k = 0; k < 30; ++k) {
    coarse.push_back(right_triangle(1.0 + 0.1 * k, 0.5 + 0.07 * k, 2));
    fine.push_back(right_triangle(1.0 + 0.1 * k, 0.5 + 0.07 * k, 32));
  }
  const atlas::PackResult a = atlas::pack_charts(coarse, 512, 4), b = atlas::pack_charts(fine, 512, 4);
  EXPECT_NEAR(a.texels_per_unit, b.texels_per_unit, 1e-9 * a.texels_per_unit);
  for (int k = 0; k < 30; ++k) {
    // The three corners: point 0, point n (end of the first row) and the last point (apex).
    EXPECT_NEAR((coarse[k].points[0] - fine[k].points[0]).norm(), 0.0, 1e-9) << k;
    EXPECT_NEAR((coarse[k].points[2] - fine[k].points[32]).norm(), 0.0, 1e-9) << k;
    EXPECT_NEAR((coarse[k].points.back() - fine[k].points.back()).norm(), 0.0, 1e-9) << k;
  }
}

TEST(PackFootprint, ManyChartsPackTheSameWhateverTheThreadCountAndAtLeastAsTightly) {
  // A sphere cut into many small charts (the situation of a dense scan): the atlas is the same
  // with 1, 2 and 3 threads, has no overlap, and is at least as full as the packer before
  // issue 19 made it.
  const Mesh before = bumpy_sphere(60, 120);
  Mesh a = before, b = before, c = before;
  UnwrapOptions o;
  o.max_chart_faces = 150;
  o.threads = 1;
  const UnwrapStats s = unwrap(a, o);
  o.threads = 2;
  unwrap(b, o);
  o.threads = 3;
  unwrap(c, o);
  EXPECT_EQ(a.uvs, b.uvs);
  EXPECT_EQ(a.uvs, c.uvs);
  EXPECT_EQ(a.uv_faces, c.uv_faces);
  EXPECT_GE(s.charts, 90);
  EXPECT_EQ(s.overlap, 0.0);
  EXPECT_EQ(s.flipped_faces, 0);
  // 0.620 now; the packer before (0 and 90 degree turns, stepped search) reached 0.577.
  EXPECT_GE(s.utilization, 0.60);
}

}  // namespace
}  // namespace texture
