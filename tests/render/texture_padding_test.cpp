#include <gtest/gtest.h>

#include <random>

#include "core/error.h"
#include "render/texture_padding.h"

namespace texture {
namespace {

// Every texel a distinct colour, so a copy can be traced to its source.
Image unique_colours(int w, int h) {
  Image a(w, h, 2);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      a.at(x, y, 0) = static_cast<float>(x);
      a.at(x, y, 1) = static_cast<float>(y);
    }
  return a;
}

// Checks fill_and_pad_atlas against a brute-force nearest-texel search.
void check_against_brute_force(int w, int h, const std::vector<std::uint8_t>& painted, int gutter) {
  const Image before = unique_colours(w, h);
  Image after = before;
  fill_and_pad_atlas(after, painted, gutter);
  double mean[2] = {0, 0};
  int count = 0;
  for (int i = 0; i < w * h; ++i)
    if (painted[i]) mean[0] += before.data[2 * i], mean[1] += before.data[2 * i + 1], ++count;
  ASSERT_GT(count, 0);
  mean[0] /= count, mean[1] /= count;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int i = y * w + x;
      if (painted[i]) {
        ASSERT_EQ(after.at(x, y, 0), before.at(x, y, 0));
        ASSERT_EQ(after.at(x, y, 1), before.at(x, y, 1));
        continue;
      }
      long best = -1;
      for (int j = 0; j < w * h; ++j)
        if (painted[j]) {
          const long dx = j % w - x, dy = j / w - y, d2 = dx * dx + dy * dy;
          if (best < 0 || d2 < best) best = d2;
        }
      if (best <= static_cast<long>(gutter) * gutter) {
        // A copy of a painted texel at exactly the nearest distance.
        const int sx = static_cast<int>(after.at(x, y, 0)), sy = static_cast<int>(after.at(x, y, 1));
        ASSERT_TRUE(sx >= 0 && sx < w && sy >= 0 && sy < h) << x << "," << y;
        ASSERT_TRUE(painted[sy * w + sx]) << x << "," << y;
        ASSERT_EQ((sx - x) * (sx - x) + (sy - y) * (sy - y), best) << x << "," << y;
      } else {
        ASSERT_NEAR(after.at(x, y, 0), mean[0], 1e-4) << x << "," << y;
        ASSERT_NEAR(after.at(x, y, 1), mean[1], 1e-4) << x << "," << y;
      }
    }
}

TEST(FillAndPadAtlas, PadsByNearestPaintedTexelThenFillsWithTheMean) {
  const int w = 40, h = 33;
  std::vector<std::uint8_t> painted(w * h, 0);
  // Two "charts" (a rectangle and a disc) and a few isolated texels.
  for (int y = 5; y < 15; ++y)
    for (int x = 4; x < 18; ++x) painted[y * w + x] = 1;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if ((x - 29) * (x - 29) + (y - 22) * (y - 22) <= 36) painted[y * w + x] = 1;
  painted[30 * w + 3] = painted[2 * w + 38] = 1;
  for (int gutter : {0, 1, 3, 6}) check_against_brute_force(w, h, painted, gutter);
}

TEST(FillAndPadAtlas, LargeGutterSparseSitesMatchesBruteForce) {
  const int w = 96, h = 80;
  std::vector<std::uint8_t> painted(w * h, 0);
  std::mt19937 rng(3);
  for (int k = 0; k < 25; ++k) painted[rng() % (w * h)] = 1;
  check_against_brute_force(w, h, painted, 40);
}

TEST(FillAndPadAtlas, NothingPaintedLeavesTheAtlasAndBadArgumentsAreErrors) {
  Image a = unique_colours(8, 8);
  const Image before = a;
  fill_and_pad_atlas(a, std::vector<std::uint8_t>(64, 0), 4);
  EXPECT_EQ(a.data, before.data);
  EXPECT_THROW(fill_and_pad_atlas(a, std::vector<std::uint8_t>(63, 1), 4), Error);
  EXPECT_THROW(fill_and_pad_atlas(a, std::vector<std::uint8_t>(64, 1), -1), Error);
  Image empty;
  EXPECT_THROW(fill_and_pad_atlas(empty, {}, 1), Error);
}

Mesh uv_mesh(const std::vector<Eigen::Vector2f>& uvs) {
  Mesh m;
  for (std::size_t i = 0; i < uvs.size(); ++i) m.positions.emplace_back(static_cast<float>(i), 0.f, 0.f);
  for (std::size_t i = 0; i + 2 < uvs.size(); i += 3)
    m.faces.emplace_back(static_cast<int>(i), static_cast<int>(i + 1), static_cast<int>(i + 2));
  m.uvs = uvs;
  m.uv_faces = m.faces;
  return m;
}

TEST(ChartCoverage, HalfAtlasTriangleCoversTexelsItTouches) {
  // uv (0,0), (1,0), (0,1) is the lower-left half: in texel space (row 0 at v = 1) the region
  // X <= Y, which a texel square [x, x+1] x [y, y+1] touches iff x <= y + 1.
  const int s = 8;
  const std::vector<std::uint8_t> c = chart_coverage(uv_mesh({{0.f, 0.f}, {1.f, 0.f}, {0.f, 1.f}}), s);
  ASSERT_EQ(c.size(), 64u);
  for (int y = 0; y < s; ++y)
    for (int x = 0; x < s; ++x) EXPECT_EQ(c[y * s + x], x <= y + 1 ? 1 : 0) << x << "," << y;
}

TEST(ChartCoverage, SliverInsideOneTexelAndClippedTriangles) {
  const int s = 16;
  // A small triangle inside texel (5, 10): u in (5/16, 6/16), v in (1 - 11/16, 1 - 10/16).
  auto c = chart_coverage(uv_mesh({{5.2f / s, 1.f - 10.3f / s}, {5.8f / s, 1.f - 10.4f / s}, {5.5f / s, 1.f - 10.9f / s}}), s);
  int total = 0;
  for (auto v : c) total += v;
  EXPECT_EQ(total, 1);
  EXPECT_EQ(c[10 * s + 5], 1);
  // UVs beyond [0, 1] only cover texels inside the atlas (no out-of-range writes).
  c = chart_coverage(uv_mesh({{-1.f, -1.f}, {3.f, -1.f}, {-1.f, 3.f}}), s);
  total = 0;
  for (auto v : c) total += v;
  EXPECT_EQ(total, s * s);
}

TEST(ChartCoverage, ErrorsWithoutUvs) {
  Mesh m = uv_mesh({{0.f, 0.f}, {1.f, 0.f}, {0.f, 1.f}});
  EXPECT_THROW(chart_coverage(m, 0), Error);
  m.uvs.clear();
  m.uv_faces.clear();
  EXPECT_THROW(chart_coverage(m, 8), Error);
}

}  // namespace
}  // namespace texture
