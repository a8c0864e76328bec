// Small scribbles (issue 15): a 24 x 24-texel scribble on a 1024 atlas covers
// far less than 1% of a view, which the reference's skip rule
// (trimap.min_update_ratio 0.01) ignored; and an edited texel that a first view
// sees too obliquely (z < trimap.edit_min_z) gets its z cache raised by that
// view, so the reference's z > z_cache + 0.2 never lets a later, better view
// refine it. A fake generator paints each view in one solid colour, so which
// view repainted a texel can be read from its colour. No diffusion models, no
// libtorch.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "paint/edit_tally.h"
#include "pipeline/painter.h"
#include "support/test_images.h"

namespace texture {
namespace {
using test::texel_diff;

// Each view's crop comes back in the colour of its view index.
class SolidViewGenerator : public ViewGenerator {
 public:
  explicit SolidViewGenerator(int size) : size_(size) {}
  Image generate(const ViewDiffusionInput& input, const std::function<void(int, int)>&) override {
    static const float kColors[2][3] = {{0.f, 0.f, 1.f}, {0.f, 1.f, 0.f}};
    const float* c = kColors[input.view_index % 2];
    Image out(size_, size_, 3);
    for (size_t i = 0; i < out.data.size(); ++i) out.data[i] = c[i % 3];
    return out;
  }

 private:
  int size_;
};

// Quads given by their corners (counter-clockwise seen from the front) and UV
// rectangles.
struct Quad {
  Eigen::Vector3f p[4];
  float u0, u1, v0, v1;
};
Mesh quads_mesh(const std::vector<Quad>& quads) {
  Mesh m;
  for (const Quad& q : quads) {
    const int b = static_cast<int>(m.positions.size());
    for (int k = 0; k < 4; ++k) m.positions.push_back(q.p[k]);
    m.uvs.push_back({q.u0, q.v0});
    m.uvs.push_back({q.u1, q.v0});
    m.uvs.push_back({q.u1, q.v1});
    m.uvs.push_back({q.u0, q.v1});
    m.faces.push_back({b, b + 1, b + 2});
    m.faces.push_back({b, b + 2, b + 3});
  }
  m.uv_faces = m.faces;
  normalize_mesh(m, 0.6f, 0.25f);
  return m;
}

MethodConfig edit_config() {
  MethodConfig c;
  c.atlas.texture_size = 1024;
  // 768 px: the square below spans about 380 pixels for its 384 texels, so
  // every texel is read by some pixel (a finer atlas than the view cannot be
  // repainted texel by texel).
  c.camera.render_size = 768;
  c.crop.image_size = 64;
  c.guide.prompt = "a red spot";
  return c;
}

Image scribbled(const Image& atlas, int x0, int y0, int w, int h) {
  Image s = atlas;
  for (int y = y0; y < y0 + h; ++y)
    for (int x = x0; x < x0 + w; ++x) {
      float* p = &s.data[(static_cast<size_t>(y) * s.width + x) * 3];
      p[0] = 1.f, p[1] = 0.f, p[2] = 0.f;
    }
  return s;
}

TEST(SmallScribble, A24TexelScribbleOnA1024AtlasIsRepaintedAndNothingFarFromIt) {
  // A square facing the camera on the middle 384 x 384 texels [320, 704)^2 of
  // the atlas (the rest is other charts' space): atlas distance = surface
  // distance.
  const float lo = 320.f / 1024.f, hi = 704.f / 1024.f;
  const Mesh mesh = quads_mesh({{{{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}}, lo, hi, lo, hi}});
  MethodConfig config = edit_config();
  config.camera.views = {{0, 90, 1.5f}};
  SolidViewGenerator generator(config.crop.image_size);
  PainterOptions options;
  options.trimap_mode = TrimapMode::scribble_edit;
  Painter painter(mesh, config, parse_paint_mode("full"), generator, options);
  const int n = config.atlas.texture_size, x0 = 500, y0 = 500, side = 24;
  const Image atlas = test::gradient_atlas(n);
  const Image scribble = scribbled(atlas, x0, y0, side, side);

  PaintState state = painter.initial_state(&scribble, &atlas);
  const ViewResult view = painter.paint_view(state);
  // The update region is well under 1% of the 768 x 768 view (the reference's
  // skip rule).
  EXPECT_LT(view.trimap.update_ratio, 0.01f);
  ASSERT_FALSE(view.skipped) << view.trimap.update_pixels << " update pixels";

  // Every scribbled texel is repainted (towards the view's blue), and the
  // texels around it.
  int scribble_changed = 0, ring_changed = 0;
  for (int y = y0; y < y0 + side; ++y)
    for (int x = x0; x < x0 + side; ++x) scribble_changed += texel_diff(state.texture, scribble, x, y) > 0.1f;
  for (int x = x0 - 16; x < x0; ++x) ring_changed += texel_diff(state.texture, scribble, x, y0 + side / 2) > 0.02f;
  EXPECT_EQ(scribble_changed, side * side);
  EXPECT_GE(ring_changed, 12);
  // Nothing far from it: the masks reach (edit_dilation + mask_dilation +
  // blur_kernel) / 2 = 37 pixels (about as many texels) beyond the pixels that
  // show the scribble.
  const int far = 48;
  int far_texels = 0;
  for (int y = 320; y < 704; ++y)
    for (int x = 320; x < 704; ++x) {
      if (x > x0 - far && x < x0 + side + far && y > y0 - far && y < y0 + side + far) continue;
      ++far_texels;
      ASSERT_EQ(texel_diff(state.texture, scribble, x, y), 0.f) << "far texel " << x << "," << y << " changed";
    }
  EXPECT_GT(far_texels, 384 * 384 / 2);
  const EditTally tally = tally_edits(state.meta);
  EXPECT_EQ(tally.edited, static_cast<size_t>(side * side));
  EXPECT_EQ(tally.pending, 0u);
}

// Two quads folded along x = 0: A faces the first view (z 1), B is turned 70
// degrees away from it (z 0.34 < edit_min_z 0.4). The second view, 10 degrees
// towards B, sees B at z 0.5: well enough to edit (>= 0.4), yet not better than
// B's z cache from the first view by the reference's 0.2 (0.5 < 0.34 + 0.2).
Mesh folded_quads() {
  const float a = 70.f * static_cast<float>(M_PI) / 180.f, c = std::cos(a), s = std::sin(a);
  // About a texel per pixel where each quad is seen best: A 96 texels wide, B
  // (half as wide on screen in the second view) 64.
  const float v0 = 300.f / 1024.f, v1 = 700.f / 1024.f;
  return quads_mesh({{{{-1, -1, 0}, {0, -1, 0}, {0, 1, 0}, {-1, 1, 0}}, 416.f / 1024.f, 0.5f, v0, v1},
                     {{{0, -1, 0}, {c, -1, -s}, {c, 1, -s}, {0, 1, 0}}, 0.5f, 576.f / 1024.f, v0, v1}});
}

int green_texels_on_b(bool refine_pending, EditTally* tally) {
  const Mesh mesh = folded_quads();
  MethodConfig config = edit_config();
  config.trimap.edit_refine_pending = refine_pending;
  config.camera.views = {{0, 90, 1.5f}, {10, 90, 1.5f}};
  SolidViewGenerator generator(config.crop.image_size);
  PainterOptions options;
  options.trimap_mode = TrimapMode::scribble_edit;
  Painter painter(mesh, config, parse_paint_mode("full"), generator, options);
  const int n = config.atlas.texture_size;
  // The scribble straddles the fold: texels 488..567 across, B's part from u =
  // 0.5 (x 512).
  const Image atlas = test::gradient_atlas(n);
  const Image scribble = scribbled(atlas, 488, 480, 80, 64);
  PaintState state = painter.initial_state(&scribble, &atlas);
  while (state.next_view < painter.view_count()) painter.paint_view(state);
  *tally = tally_edits(state.meta);
  int green = 0;
  for (int y = 480; y < 544; ++y)
    for (int x = 524; x < 564; ++x) {  // B's part, away from the fold
      const float* p = &state.texture.data[(static_cast<size_t>(y) * n + x) * 3];
      green += p[1] > 0.5f && p[0] < 0.5f;
    }
  return green;
}

TEST(SmallScribble, AnEditedTexelFirstSeenObliquelyIsRefinedByALaterViewThatSeesItWell) {
  EditTally tally;
  const int green = green_texels_on_b(true, &tally);
  EXPECT_GT(green, 40 * 64 * 9 / 10) << "the second view (green) did not repaint B's part of the scribble";
  EXPECT_GT(tally.refined(), 0u);
  EXPECT_EQ(tally.pending, 0u) << "edited texels that a view sees at z >= 0.4 stayed unrefined";
  // The reference's rule alone (edit_refine_pending false) leaves much of B's part as it was
  // after the first view (its z cache, 0.34, blocks z 0.5 > cache + 0.2), with edited texels
  // still pending: the case the pending channel exists for.
  EditTally reference;
  const int reference_green = green_texels_on_b(false, &reference);
  std::printf("fold: %d green texels with the pending rule, %d with the reference's; %zu pending\n", green,
              reference_green, reference.pending);
  EXPECT_LT(reference_green, green * 3 / 4);
  EXPECT_GT(reference.pending, 0u);
}

}  // namespace
}  // namespace texture
