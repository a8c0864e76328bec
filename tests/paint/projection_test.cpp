// The projection back to the atlas on hand-built frames: the direct solver recovers a texture
// the frame sees densely and leaves unseen texels alone, Adam decreases the same loss but
// less, and the mask rules (strict mode) and bad input.
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "paint/projection.h"
#include "nn/adam/projection_adam.h"
#include "paint/texel_taps.h"

namespace texture {
namespace {

// A 48x48 view whose object (a centred 40x40 square) maps smoothly (slightly warped) onto
// the texture region [0.1, 0.6] x [0.2, 0.7] of a 16x16 atlas: about 6 pixels per texel, so
// every texel inside the region is determined.
RasterFrame warped_frame() {
  RasterFrame f;
  f.width = f.height = 48;
  f.face_id.assign(f.pixels(), -1);
  f.uv.assign(2 * f.pixels(), 0.f);
  f.depth.assign(f.pixels(), 0.f);
  f.normal_z.assign(f.pixels(), 0.f);
  f.mask.assign(f.pixels(), 0);
  for (int y = 4; y < 44; ++y)
    for (int x = 4; x < 44; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * 48 + x;
      const float s = (x - 4 + 0.5f) / 40.f, t = (y - 4 + 0.5f) / 40.f;
      f.uv[2 * i] = 0.1f + 0.5f * s + 0.03f * std::sin(3.f * t);
      f.uv[2 * i + 1] = 0.7f - 0.5f * t + 0.02f * std::sin(2.f * s);
      f.face_id[i] = 0;
      f.mask[i] = 1;
      f.depth[i] = 0.75f;
      f.normal_z[i] = 0.8f;
    }
  return f;
}

Image procedural_texture(int n) {
  Image t(n, n, 3);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      t.at(x, y, 0) = 0.5f + 0.4f * std::sin(0.9f * x);
      t.at(x, y, 1) = 0.5f + 0.4f * std::cos(0.7f * y);
      t.at(x, y, 2) = ((x + y) % 3) / 3.f + 0.1f;
    }
  return t;
}

ProjectionProblem problem_for(const RasterFrame& f, const Image& truth, const Image& meta_truth) {
  ProjectionProblem p;
  p.frame = &f;
  p.background = Image(f.width, f.height, 3, 0.2f);
  p.target = render_from_frame(f, truth, &p.background, true);
  p.weights = Image(f.width, f.height, 1, 0.f);
  for (std::size_t i = 0; i < f.pixels(); ++i) p.weights.data[i] = f.mask[i] ? 1.f : 0.f;
  p.z_cache = render_from_frame(f, meta_truth, nullptr, false);
  return p;
}

TEST(DirectSolver, RecoversADenselySeenTextureAndLeavesUnseenTexelsAlone) {
  const RasterFrame f = warped_frame();
  const Image truth = procedural_texture(16);
  Image meta_truth(16, 16, 3, 0.f);
  for (auto& v : meta_truth.data) v = 0.6f;
  const ProjectionProblem p = problem_for(f, truth, meta_truth);
  Image tex(16, 16, 3, 0.5f), meta(16, 16, 3, 0.f);
  const double before = projection_loss(p, tex, meta).total();
  const ProjectionResult r = solve_projection_direct(p, tex, meta);
  EXPECT_GT(before, 1e-3);
  EXPECT_LT(r.loss.rgb, 1e-10);
  EXPECT_LT(r.loss.meta, 1e-10);
  // Texels whose footprint the view covers are recovered; a texel the view never touches
  // keeps its start value.
  EXPECT_NEAR(tex.at(5, 7, 0), truth.at(5, 7, 0), 1e-4f);
  EXPECT_NEAR(tex.at(6, 8, 2), truth.at(6, 8, 2), 1e-4f);
  EXPECT_EQ(tex.at(15, 15, 1), 0.5f);
  EXPECT_EQ(meta.at(15, 0, 0), 0.f);
  // The meta texture's other channels are not touched.
  EXPECT_EQ(meta.at(5, 7, 1), 0.f);
}

TEST(DirectSolver, LossNoHigherThanAdam) {
  const RasterFrame f = warped_frame();
  const Image truth = procedural_texture(16);
  Image meta_truth(16, 16, 3, 0.4f);
  const ProjectionProblem p = problem_for(f, truth, meta_truth);
  Image tex_d(16, 16, 3, 0.5f), meta_d(16, 16, 3, 0.f);
  Image tex_a = tex_d, meta_a = meta_d;
  const ProjectionResult d = solve_projection_direct(p, tex_d, meta_d);
  AdamOptions opt;
  const ProjectionResult a = solve_projection_adam(p, tex_a, meta_a, opt);
  ASSERT_EQ(a.loss_curve.size(), 200u);
  EXPECT_LT(a.loss_curve.back(), a.loss_curve.front());  // Adam does descend
  EXPECT_LE(d.loss.total(), a.loss.total());
}

TEST(ProjectionMask, StrictModeDropsPixelsAnEarlierViewSawBetter) {
  const int n = 60;
  Mask object(n, n, 0), update(n, n, 0);
  for (int y = 5; y < 55; ++y)
    for (int x = 5; x < 55; ++x) object.at(x, y) = update.at(x, y) = 1;
  Image z(n, n, 1, 0.5f), cache(n, n, 3, 0.f);
  for (int y = 0; y < n; ++y) cache.at(30, y, 0) = 0.75f;  // 0.5 + 0.2 < 0.75: was better
  for (int y = 0; y < n; ++y) cache.at(31, y, 0) = 0.65f;  // not better by the tolerance
  ProjectionConfig cfg;
  const ProjectionMask m = projection_mask(object, update, z, cache, cfg);
  EXPECT_EQ(m.weights.at(30, 30), 0.f);
  EXPECT_GT(m.weights.at(31, 30), 0.5f);
  EXPECT_EQ(m.weights.at(6, 30), 0.f);  // outside the 5x5-eroded object
  EXPECT_GT(m.weights.at(7, 30), 0.5f);
  cfg.strict_projection = false;
  const ProjectionMask loose = projection_mask(object, update, z, cache, cfg);
  EXPECT_GT(loose.weights.at(30, 30), 0.5f);
  Image zc = cache;
  update_z_cache(zc, z);
  EXPECT_EQ(zc.at(30, 3, 0), 0.75f);
  EXPECT_EQ(zc.at(2, 3, 0), 0.5f);
}

TEST(Projection, BadInputIsAnError) {
  const RasterFrame f = warped_frame();
  const Image truth = procedural_texture(16);
  ProjectionProblem p = problem_for(f, truth, Image(16, 16, 3, 0.f));
  Image tex(16, 16, 3, 0.5f), meta(16, 16, 3, 0.f);
  Image wrong_meta(8, 8, 3, 0.f);
  EXPECT_THROW(solve_projection_direct(p, tex, wrong_meta), Error);
  p.target = Image(10, 10, 3);
  EXPECT_THROW(solve_projection_direct(p, tex, meta), Error);
  p = problem_for(f, truth, Image(16, 16, 3, 0.f));
  p.target.data[100] = NAN;
  EXPECT_THROW(solve_projection_direct(p, tex, meta), Error);
  RasterFrame no_uv = f;
  no_uv.uv.clear();
  p = problem_for(f, truth, Image(16, 16, 3, 0.f));
  p.frame = &no_uv;
  EXPECT_THROW(solve_projection_direct(p, tex, meta), Error);
}

TEST(TexelTaps, GridSampleBorderRule) {
  // u = 0 is clamped to the centre of texel 0 (border padding), v = 1 is row 0.
  TexelTaps t = texel_taps(0.f, 1.f, 8, 8);
  EXPECT_EQ(t.index[0], 0);
  EXPECT_FLOAT_EQ(t.weight[0], 1.f);
  // A texel centre: x = u * 8 - 0.5 = 3 exactly.
  t = texel_taps(3.5f / 8.f, 1.f - 2.5f / 8.f, 8, 8);
  EXPECT_EQ(t.index[0], 2 * 8 + 3);
  EXPECT_FLOAT_EQ(t.weight[0], 1.f);
  // The last column: the east neighbour is outside and dropped.
  t = texel_taps(1.f, 0.5f, 8, 8);
  EXPECT_EQ(t.index[1], -1);
  EXPECT_EQ(t.index[0] % 8, 7);
}

}  // namespace
}  // namespace texture
