// Scribble editing's invariants (METHOD.md s6, issue 7) on the tiny random-weight diffusion
// stack: the texels the user changed are repainted, and every texel farther from them than the
// method's masks can reach is left exactly as it was. The bound comes from the config, not from
// what the run reports, so a pipeline that repainted more (or everything) fails here.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "support/test_images.h"
#include "nn/diffusion/runtime.h"
#include "image/ops.h"
#include "nn/diffusion_generator.h"
#include "pipeline/painter.h"
#include "pipeline/pipeline_fixtures.h"
#include "render/camera.h"
#include "render/rasterizer.h"

namespace texture {
namespace {

using test::gradient_atlas;

// The four texels a bilinear lookup at a pixel's UV reads (align_corners=false, v up).
template <typename F>
void for_each_tap(float u, float v, int n, F&& f) {
  const float x = u * n - 0.5f, y = (1.f - v) * n - 0.5f;
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  for (int dy = 0; dy <= 1; ++dy)
    for (int dx = 0; dx <= 1; ++dx) f(static_cast<size_t>(std::clamp(y0 + dy, 0, n - 1)) * n + std::clamp(x0 + dx, 0, n - 1));
}
size_t nearest_texel(float u, float v, int n) {
  const int x = std::clamp(static_cast<int>(std::lround(u * n - 0.5f)), 0, n - 1);
  const int y = std::clamp(static_cast<int>(std::lround((1.f - v) * n - 0.5f)), 0, n - 1);
  return static_cast<size_t>(y) * n + x;
}

float max_channel_diff(const Image& a, const Image& b, size_t t) {
  float d = 0.f;
  for (int c = 0; c < 3; ++c) d = std::max(d, std::fabs(a.data[t * 3 + c] - b.data[t * 3 + c]));
  return d;
}

TEST(ScribbleEdit, RepaintsTheScribbleAndLeavesTexelsOutOfTheMasksReachUnchanged) {
  // One intra-op thread: this test's tiny ops are latency-bound, and OpenMP's spinning between
  // them costs far more than it saves on a loaded CI machine.
  diffusion::init_torch_runtime(1);
  Mesh mesh = test::uv_sphere();
  normalize_mesh(mesh, 0.6f, 0.25f);
  MethodConfig config = test::fast_config();
  // 256 px renders: the masks' reach (below) is fixed in pixels, so the object must be large
  // enough for part of the front view to lie beyond it.
  config.camera.render_size = 256;
  config.camera.views = {{0, 60, 1.5f}, {90, 60, 1.5f}, {180, 60, 1.5f}, {270, 60, 1.5f}};
  const auto& models = test::tiny_models_dir();
  DiffusionViewGenerator generator(config, {(models / "depth").string(), (models / "inpaint").string(), ""});
  PainterOptions options;
  options.trimap_mode = TrimapMode::scribble_edit;
  Painter painter(mesh, config, parse_paint_mode("full"), generator, options);

  // The scribble: a red 4x4-texel patch on the part of the sphere the first view faces
  // (azimuth 0 looks along -z at longitude 90 degrees, u = 0.25; polar 60 at v = 2/3).
  const int n = config.atlas.texture_size;
  Image atlas = gradient_atlas(n);
  // A few texels on the far side that happen to have the sentinel colour: the user's texture
  // is complete, so editing must keep them too (not "generate" or fill them as unpainted).
  for (int y = 19; y < 22; ++y)
    for (int x = 46; x < 49; ++x)
      for (int c = 0; c < 3; ++c) atlas.data[(static_cast<size_t>(y) * n + x) * 3 + c] = config.trimap.default_color[c];
  Image scribble = atlas;
  std::vector<std::uint8_t> edited(static_cast<size_t>(n) * n, 0);
  for (int y = 19; y < 23; ++y)
    for (int x = 14; x < 18; ++x) {
      const size_t t = static_cast<size_t>(y) * n + x;
      scribble.data[t * 3 + 0] = 1.f;
      scribble.data[t * 3 + 1] = 0.f;
      scribble.data[t * 3 + 2] = 0.f;
      edited[t] = 1;
    }

  // How far (Chebyshev, in pixels) the method's masks reach from a pixel that shows an edited
  // texel: refine = dilate(edited, edit_dilation) (the 5x5 opening never grows it; nothing is
  // generated, the atlas holds no sentinel colour), then the projection weight
  // m_s = blur(dilate(update, mask_dilation), blur_kernel). Half of each odd kernel.
  const int reach = config.trimap.edit_dilation / 2 + config.projection.mask_dilation / 2 +
                    config.projection.blur_kernel / 2;
  std::vector<std::uint8_t> may_change(edited.size(), 0), visible(edited.size(), 0), edited_clear(edited.size(), 0);
  for (const ViewSpec& view : config.camera.views) {
    const RasterFrame frame = rasterize(mesh, orbit_camera(view, config.camera, config.camera.render_size));
    Mask shows_edit(frame.width, frame.height, 0), object(frame.width, frame.height);
    object.data = frame.mask;
    const Mask inner = erode(object, config.projection.mask_erosion);
    for (size_t i = 0; i < frame.pixels(); ++i) {
      if (!frame.mask[i]) continue;
      for_each_tap(frame.uv[2 * i], frame.uv[2 * i + 1], n, [&](size_t t) { shows_edit.data[i] |= edited[t]; });
      if (!inner.data[i]) continue;
      const size_t t = nearest_texel(frame.uv[2 * i], frame.uv[2 * i + 1], n);
      visible[t] = 1;
      // Edited texels this view shows well inside the object and facing it (z >= edit_min_z),
      // and not near the scribble's border (the opening may trim there): they must be repainted.
      if (edited[t] && frame.normal_z[i] >= config.trimap.edit_min_z + 0.1f) edited_clear[t] = 1;
    }
    const Mask reached = dilate(shows_edit, 2 * reach + 1);
    for (size_t i = 0; i < frame.pixels(); ++i)
      if (frame.mask[i] && reached.data[i])
        for_each_tap(frame.uv[2 * i], frame.uv[2 * i + 1], n, [&](size_t t) { may_change[t] = 1; });
  }

  PaintState state = painter.initial_state(&scribble, &atlas);
  int painted_views = 0;
  while (state.next_view < painter.view_count()) painted_views += !painter.paint_view(state).skipped;
  // The back views see nothing edited: they are skipped (update area below 1%), the front one is not.
  EXPECT_GE(painted_views, 1);
  EXPECT_LT(painted_views, painter.view_count());

  size_t outside = 0, edited_count = 0, edited_changed = 0;
  for (size_t t = 0; t < edited.size(); ++t) {
    if (!may_change[t]) {
      outside += visible[t];
      ASSERT_LE(max_channel_diff(state.texture, scribble, t), 1.f / 255.f)
          << "texel " << t << " (x " << t % n << ", y " << t / n << ") is out of the masks' reach but changed";
    }
    if (edited_clear[t]) {
      ++edited_count;
      edited_changed += max_channel_diff(state.texture, scribble, t) > 2.f / 255.f;
    }
  }
  // Finishing (fill and gutter padding) leaves an edited texture as it is: nothing is unpainted.
  const Image finished = painter.finished_texture(state);
  for (size_t t = 0; t < edited.size(); ++t)
    ASSERT_LE(max_channel_diff(finished, state.texture, t), 0.f) << "finishing changed texel " << t;
  // Not vacuous: many texels some view shows lie out of reach, so repainting everything fails.
  size_t visible_count = 0;
  for (auto v : visible) visible_count += v;
  EXPECT_GT(outside, visible_count / 4) << outside << " of " << visible_count << " visible texels out of reach";
  ASSERT_GT(edited_count, 4u);
  std::printf("scribble edit: %d of %d views painted, %zu of %zu visible texels out of reach, %zu of %zu edited texels repainted\n",
              painted_views, painter.view_count(), outside, visible_count, edited_changed, edited_count);
  EXPECT_EQ(edited_changed, edited_count) << edited_changed << " of " << edited_count << " edited texels repainted";
}

}  // namespace
}  // namespace texture
