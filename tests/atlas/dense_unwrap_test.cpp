// The dense-mesh path of the unwrap (issue 19) at small sizes: charts above
// UnwrapOptions::max_chart_faces are cut before flattening, the cut and the parallel flattening
// give the same atlas whatever the thread count, and the atlas stays valid.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "atlas/atlas_stats.h"
#include "atlas/charts.h"
#include "atlas/unwrap.h"
#include "core/error.h"

namespace texture {
namespace {

constexpr float kPi = 3.14159265f;

// A bumpy sphere (not coplanar, not one developable chart), rings x segments quads.
Mesh bumpy_sphere(int rings, int segments) {
  Mesh m;
  for (int r = 0; r <= rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const float th = kPi * r / rings, ph = 2 * kPi * s / segments;
      const float radius = 1.f + 0.03f * std::sin(7 * th) * std::cos(5 * ph);
      m.positions.emplace_back(radius * std::sin(th) * std::cos(ph), radius * std::cos(th),
                               radius * std::sin(th) * std::sin(ph));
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

// Faces per UV chart (faces joined through shared UV vertices), independent of the unwrapper.
std::vector<int> uv_chart_sizes(const Mesh& m) {
  std::vector<int> parent(m.uvs.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (const auto& t : m.uv_faces)
    for (int k = 1; k < 3; ++k) parent[find(t[k])] = find(t[0]);
  std::vector<int> size(m.uvs.size(), 0);
  for (const auto& t : m.uv_faces) ++size[find(t[0])];
  size.erase(std::remove(size.begin(), size.end(), 0), size.end());
  return size;
}

TEST(DenseUnwrap, ChartsAreCutToTheMaximumSize) {
  const Mesh before = bumpy_sphere(60, 120);  // 14160 faces
  Mesh capped = before, uncapped = before;
  UnwrapOptions o;
  o.max_chart_faces = 600;
  const UnwrapStats s = unwrap(capped, o);
  for (int size : uv_chart_sizes(capped)) EXPECT_LE(size, 600);
  EXPECT_GE(s.charts, static_cast<int>(before.faces.size()) / 600);
  EXPECT_EQ(s.flipped_faces, 0);
  EXPECT_LE(s.overlap, 0.001);
  EXPECT_LE(s.stretch_l2, 1.2);
  EXPECT_DOUBLE_EQ(atlas::uv_out_of_range(capped), 0.0);
  // Without the bound the same sphere has charts far above it (so the bound is what cut them).
  unwrap(uncapped);
  const std::vector<int> sizes = uv_chart_sizes(uncapped);
  EXPECT_GT(*std::max_element(sizes.begin(), sizes.end()), 600);
}

TEST(DenseUnwrap, CutAndParallelFlatteningDoNotDependOnTheThreadCount) {
  const Mesh before = bumpy_sphere(40, 80);
  Mesh a = before, b = before, c = before;
  UnwrapOptions o;
  o.max_chart_faces = 300;
  o.threads = 1;
  unwrap(a, o);
  o.threads = 2;
  unwrap(b, o);
  o.threads = 3;
  unwrap(c, o);
  ASSERT_EQ(a.uvs.size(), b.uvs.size());
  EXPECT_EQ(a.uvs, b.uvs);
  EXPECT_EQ(a.uv_faces, b.uv_faces);
  EXPECT_EQ(a.uvs, c.uvs);
}

TEST(DenseUnwrap, ExtentSeedsSplitIntoTwoConnectedHalves) {
  const Mesh m = bumpy_sphere(20, 40);
  const atlas::Surface surface = atlas::build_surface(m);
  std::vector<int> faces(m.faces.size());
  std::iota(faces.begin(), faces.end(), 0);
  const std::vector<int> label = atlas::split_in_two(surface, faces, atlas::SplitSeeds::extent);
  const long zeros = std::count(label.begin(), label.end(), 0), ones = std::count(label.begin(), label.end(), 1);
  EXPECT_EQ(zeros + ones, static_cast<long>(faces.size()));  // connected: every face reached
  // Seeds at the two ends of the longest side: halves of comparable size.
  EXPECT_GT(zeros, static_cast<long>(faces.size()) / 4);
  EXPECT_GT(ones, static_cast<long>(faces.size()) / 4);
}

TEST(DenseUnwrap, RejectsANonPositiveMaximumChartSize) {
  Mesh m = bumpy_sphere(6, 8);
  UnwrapOptions o;
  o.max_chart_faces = 0;
  EXPECT_THROW(unwrap(m, o), Error);
}

}  // namespace
}  // namespace texture
