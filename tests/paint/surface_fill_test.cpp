// The surface fill (paint/surface_fill.h) on a flat strip whose two halves are separate UV
// charts (the right one turned a quarter in the atlas): an atlas painted with a colour gradient
// by surface position, a band across the seam left unpainted. On a flat surface a linear
// gradient is harmonic, so the fill must reproduce it; each chart's side of the band touches
// painted texels on one side only, so the band is right only when the fill crosses the seam.
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "core/error.h"
#include "paint/surface_fill.h"

namespace texture {
namespace {

constexpr int kAtlas = 128;
constexpr int kCells = 8;  // per unit of length

// The strip [0, 2] x [0, 1] in the z = 0 plane. `shared_seam`: the halves share the vertices
// on x = 1 (a UV seam through shared edges); otherwise each half has its own (the strip is
// cut in two, and the fill may not cross).
Mesh strip(bool shared_seam) {
  Mesh m;
  const int nx = 2 * kCells, ny = kCells;
  auto position_index = [&](int i, int j, bool right) {
    if (!shared_seam && right && i == kCells) return (ny + 1) * (nx + 1) + j;  // duplicated seam column
    return j * (nx + 1) + i;
  };
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i)
      m.positions.emplace_back(static_cast<float>(i) / kCells, static_cast<float>(j) / kCells, 0.f);
  if (!shared_seam)
    for (int j = 0; j <= ny; ++j) m.positions.emplace_back(1.f, static_cast<float>(j) / kCells, 0.f);
  // UVs: left half (x, y) -> (0.05 + 0.4 x, 0.05 + 0.4 y); right half turned a quarter:
  // (x, y) -> (0.55 + 0.4 y, 0.05 + 0.4 (x - 1)).
  auto uv_index = [&](int i, int j, bool right) { return (right ? (ny + 1) * (nx + 1) : 0) + j * (nx + 1) + i; };
  m.uvs.resize(2 * (ny + 1) * (nx + 1), Eigen::Vector2f::Zero());
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const float x = static_cast<float>(i) / kCells, y = static_cast<float>(j) / kCells;
      m.uvs[uv_index(i, j, false)] = {0.05f + 0.4f * x, 0.05f + 0.4f * y};
      m.uvs[uv_index(i, j, true)] = {0.55f + 0.4f * y, 0.05f + 0.4f * (x - 1.f)};
    }
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const bool right = i >= kCells;
      const int a = position_index(i, j, right), b = position_index(i + 1, j, right);
      const int c = position_index(i + 1, j + 1, right), d = position_index(i, j + 1, right);
      const int ua = uv_index(i, j, right), ub = uv_index(i + 1, j, right);
      const int uc = uv_index(i + 1, j + 1, right), ud = uv_index(i, j + 1, right);
      m.faces.emplace_back(a, b, c);
      m.uv_faces.emplace_back(ua, ub, uc);
      m.faces.emplace_back(a, c, d);
      m.uv_faces.emplace_back(ua, uc, ud);
    }
  return m;
}

// Surface position of a texel centre of the strip's atlas, or false outside both charts.
bool texel_position(int x, int y, Eigen::Vector2f& p) {
  const float u = (x + 0.5f) / kAtlas, v = 1.f - (y + 0.5f) / kAtlas;
  if (u >= 0.05f && u <= 0.45f && v >= 0.05f && v <= 0.45f) {
    p = {(u - 0.05f) / 0.4f, (v - 0.05f) / 0.4f};
    return true;
  }
  if (u >= 0.55f && u <= 0.95f && v >= 0.05f && v <= 0.45f) {
    p = {1.f + (v - 0.05f) / 0.4f, (u - 0.55f) / 0.4f};
    return true;
  }
  return false;
}

// Along the strip only: a gradient across it would not meet the free (Neumann) condition of the
// strip's long edges, and the harmonic fill rightly bends it there.
std::array<float, 3> gradient(const Eigen::Vector2f& p) { return {0.5f * p.x(), 0.2f + 0.3f * p.x(), 1.f - 0.4f * p.x()}; }

bool in_band(const Eigen::Vector2f& p) { return p.x() > 0.7f && p.x() < 1.4f; }

struct Outcome {
  double fill_error = 0;  // mean |colour - gradient| over the band's texels the fill coloured
  double mean_error = 0;  // the same for the mean painted colour
  std::size_t band = 0, filled = 0, filled_outside_band = 0;
};

Outcome fill_band(const Mesh& mesh) {
  Image atlas(kAtlas, kAtlas, 3, 0.f);
  std::vector<std::uint8_t> painted(kAtlas * kAtlas, 0);
  double mean[3] = {0, 0, 0};
  std::size_t count = 0;
  for (int y = 0; y < kAtlas; ++y)
    for (int x = 0; x < kAtlas; ++x) {
      Eigen::Vector2f p;
      if (!texel_position(x, y, p) || in_band(p)) continue;
      const auto c = gradient(p);
      for (int ch = 0; ch < 3; ++ch) atlas.at(x, y, ch) = c[ch], mean[ch] += c[ch];
      painted[y * kAtlas + x] = 1;
      ++count;
    }
  const std::vector<std::uint8_t> filled = fill_from_surface(mesh, atlas, painted, 2);
  Outcome o;
  for (int y = 0; y < kAtlas; ++y)
    for (int x = 0; x < kAtlas; ++x) {
      Eigen::Vector2f p;
      const bool on_surface = texel_position(x, y, p);
      if (filled[y * kAtlas + x]) ++o.filled;
      if (!on_surface || !in_band(p)) {
        if (filled[y * kAtlas + x] && on_surface) ++o.filled_outside_band;
        continue;
      }
      ++o.band;
      if (!filled[y * kAtlas + x]) continue;
      const auto c = gradient(p);
      for (int ch = 0; ch < 3; ++ch) {
        o.fill_error += std::fabs(atlas.at(x, y, ch) - c[ch]) / 3.0;
        o.mean_error += std::fabs(mean[ch] / count - c[ch]) / 3.0;
      }
    }
  o.fill_error /= std::max<std::size_t>(1, o.band);
  o.mean_error /= std::max<std::size_t>(1, o.band);
  return o;
}

TEST(SurfaceFill, ContinuesAGradientAcrossASeam) {
  const Outcome o = fill_band(strip(true));
  std::printf("band %zu texels, filled %zu; mean |error| fill %.4f, mean colour %.4f\n", o.band, o.filled,
              o.fill_error, o.mean_error);
  EXPECT_EQ(o.filled_outside_band, 0u);  // painted texels are never changed
  EXPECT_GE(o.filled, o.band);           // every band texel (and the chart-border texels) coloured
  // A texel of the band is 1/51 of the strip's length: the gradient changes by ~0.01 per texel.
  EXPECT_LT(o.fill_error, 0.01);
  EXPECT_GT(o.mean_error, 0.05);  // the mean colour would fail the bound above five times over
}

TEST(SurfaceFill, DoesNotCrossACut) {
  // The same strip cut at x = 1: each side of the band only sees its own border, so its colours
  // stay flat toward the cut and the error is many times the seam case's.
  const Outcome cut = fill_band(strip(false));
  const Outcome seam = fill_band(strip(true));
  std::printf("cut strip: mean |error| %.4f (seam %.4f)\n", cut.fill_error, seam.fill_error);
  EXPECT_GT(cut.fill_error, 4 * seam.fill_error);
  EXPECT_GT(cut.fill_error, 0.02);
}

TEST(SurfaceFill, LeavesChartsWithNoPaintedTexelAlone) {
  const Mesh mesh = strip(false);
  Image atlas(kAtlas, kAtlas, 3, 0.25f);
  std::vector<std::uint8_t> painted(kAtlas * kAtlas, 0);
  for (int y = 0; y < kAtlas; ++y)
    for (int x = 0; x < kAtlas; ++x) {
      Eigen::Vector2f p;
      if (texel_position(x, y, p) && p.x() < 0.5f) {
        atlas.at(x, y, 0) = 1.f;
        painted[y * kAtlas + x] = 1;
      }
    }
  SurfaceFillStats stats;
  const auto filled = fill_from_surface(mesh, atlas, painted, 1, &stats);
  for (int y = 0; y < kAtlas; ++y)
    for (int x = 0; x < kAtlas; ++x) {
      Eigen::Vector2f p;
      if (!texel_position(x, y, p)) continue;
      if (p.x() > 1.f) {
        EXPECT_FALSE(filled[y * kAtlas + x]);  // the cut-off half: nothing to continue
        EXPECT_FLOAT_EQ(atlas.at(x, y, 0), 0.25f);
      } else if (p.x() > 0.6f) {
        EXPECT_TRUE(filled[y * kAtlas + x]);
        EXPECT_NEAR(atlas.at(x, y, 0), 1.f, 1e-3f);  // the only colour around it
      }
    }
  EXPECT_GT(stats.unreachable_texels, 0u);
}

TEST(SurfaceFill, RejectsBadInput) {
  Image atlas(8, 8, 3);
  Mesh no_uvs;
  no_uvs.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  no_uvs.faces = {{0, 1, 2}};
  EXPECT_THROW(fill_from_surface(no_uvs, atlas, std::vector<std::uint8_t>(64, 0)), Error);
  EXPECT_THROW(fill_from_surface(strip(true), atlas, std::vector<std::uint8_t>(63, 0)), Error);
}

}  // namespace
}  // namespace texture
