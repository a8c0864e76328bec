#include "paint/trimap.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.h"
#include "image/ops.h"

namespace texture {
namespace {

void require_plane(const Image& img, int w, int h, int channels, const char* what) {
  if (img.width != w || img.height != h || img.channels != channels ||
      img.data.size() != static_cast<std::size_t>(w) * h * channels)
    fail(std::string("trimap: ") + what + " must be " + std::to_string(w) + "x" + std::to_string(h) + "x" +
         std::to_string(channels) + ", got " + std::to_string(img.width) + "x" + std::to_string(img.height) +
         "x" + std::to_string(img.channels));
}

}  // namespace

TrimapMode trimap_mode(bool has_initial_texture, bool has_reference_texture) {
  if (!has_initial_texture) return TrimapMode::generation;  // reference_texture is not looked at
  return has_reference_texture ? TrimapMode::scribble_edit : TrimapMode::initial_texture;
}

TrimapInputs trimap_inputs_from_render(const RasterFrame& frame, const Image& rgb_raw, const Image& meta_render) {
  const int w = frame.width, h = frame.height;
  if (frame.depth.size() != frame.pixels() || frame.normal_z.size() != frame.pixels() ||
      frame.mask.size() != frame.pixels())
    fail("trimap: the raster frame is incomplete");
  if (meta_render.width != w || meta_render.height != h || meta_render.channels < 2)
    fail("trimap: the meta render must match the frame and have at least 2 channels");
  TrimapInputs in;
  in.rgb_raw = rgb_raw;
  in.depth = Image(w, h, 1);
  in.z_normals = Image(w, h, 1);
  in.z_cache = Image(w, h, 1);
  in.edited = Image(w, h, 1);
  in.mask = Mask(w, h);
  for (std::size_t i = 0; i < frame.pixels(); ++i) {
    in.depth.data[i] = frame.depth[i];
    in.z_normals.data[i] = std::min(std::max(frame.normal_z[i], 0.f), 1.f);
    const float* m = &meta_render.data[i * meta_render.channels];
    in.z_cache.data[i] = std::min(std::max(m[0], 0.f), 1.f);
    in.edited.data[i] = std::min(std::max(m[1], 0.f), 1.f);
    if (meta_render.channels >= 3) {
      if (in.pending.empty()) in.pending = Image(w, h, 1);
      in.pending.data[i] = std::min(std::max(m[2], 0.f), 1.f);
    }
    in.mask.data[i] = frame.mask[i] != 0;
  }
  return in;
}

Trimap calculate_trimap(const TrimapInputs& in, TrimapMode mode, const TrimapConfig& cfg) {
  const int w = in.rgb_raw.width, h = in.rgb_raw.height;
  if (w < 1 || h < 1) fail("trimap: empty render");
  require_plane(in.rgb_raw, w, h, 3, "the rgb render");
  require_plane(in.depth, w, h, 1, "the depth render");
  require_plane(in.z_normals, w, h, 1, "the z-normal image");
  require_plane(in.z_cache, w, h, 1, "the z cache");
  require_plane(in.edited, w, h, 1, "the edit mask");
  if (!in.pending.empty()) require_plane(in.pending, w, h, 1, "the pending-edit mask");
  if (in.mask.width != w || in.mask.height != h || in.mask.size() != static_cast<std::size_t>(w) * h)
    fail("trimap: the object mask does not match the render size");
  const std::size_t n = static_cast<std::size_t>(w) * h;

  Trimap t;
  // Sentinel test: L1 distance summed over the channels in float32, on the raw render
  // including its background (a near-magenta background counts as unpainted, as in the
  // reference).
  t.exact_generate = Mask(w, h);
  for (std::size_t i = 0; i < n; ++i) {
    const float* p = &in.rgb_raw.data[3 * i];
    float diff = std::fabs(p[0] - cfg.default_color[0]);
    diff += std::fabs(p[1] - cfg.default_color[1]);
    diff += std::fabs(p[2] - cfg.default_color[2]);
    t.exact_generate.data[i] = diff < cfg.sentinel_l1;
  }
  t.generate = dilate(t.exact_generate, cfg.generate_dilation);
  t.update = t.generate;

  Mask object(w, h);
  for (std::size_t i = 0; i < n; ++i) object.data[i] = in.depth.data[i] != 0.f;
  t.object_eroded = erode(object, cfg.object_erosion);

  // Refine candidates: a strictly better view than the cached one (z > cache + thr in float32).
  Mask refine(w, h);
  for (std::size_t i = 0; i < n; ++i) refine.data[i] = in.z_normals.data[i] > in.z_cache.data[i] + cfg.z_update_thr;
  switch (mode) {
    case TrimapMode::generation:
      // Never-painted pixels (exact zero cache) are generated, not refined.
      for (std::size_t i = 0; i < n; ++i)
        if (in.z_cache.data[i] == 0.f) refine.data[i] = 0;
      break;
    case TrimapMode::scribble_edit:
      // Not yet refined and seen well enough: refine it now, whatever the z cache says.
      if (cfg.edit_refine_pending && !in.pending.empty())
        for (std::size_t i = 0; i < n; ++i)
          if (in.pending.data[i] > 0.f && in.z_normals.data[i] >= cfg.edit_min_z) refine.data[i] = 1;
      for (std::size_t i = 0; i < n; ++i)
        if (in.edited.data[i] == 0.f) refine.data[i] = 0;
      refine = dilate(refine, cfg.edit_dilation);
      t.refine_dilated = refine;
      for (std::size_t i = 0; i < n; ++i)
        if (!in.mask.data[i] || in.z_normals.data[i] < cfg.edit_min_z) refine.data[i] = 0;
      break;
    case TrimapMode::initial_texture:
      for (std::size_t i = 0; i < n; ++i)
        if (!in.mask.data[i]) refine.data[i] = 0;
      break;
  }
  t.refine_opened_in = refine;
  // The opening removes refine regions thinner than the kernel.
  t.refine_eroded = erode(refine, cfg.refine_opening);
  t.refine = dilate(t.refine_eroded, cfg.refine_opening);

  std::size_t count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (t.refine.data[i]) t.update.data[i] = 1;
    if (!t.object_eroded.data[i] && !t.generate.data[i]) t.update.data[i] = 0;
    count += t.update.data[i];
  }
  t.update_ratio = static_cast<float>(count) / static_cast<float>(n);
  t.update_pixels = count;
  return t;
}

Image trimap_overlay(const Trimap& trimap, const Image& rgb) {
  const int w = trimap.update.width, h = trimap.update.height;
  if (rgb.width != w || rgb.height != h || rgb.channels < 3) fail("trimap overlay: the render does not match the trimap");
  Image out(w, h, 3);
  for (std::size_t i = 0; i < trimap.update.size(); ++i) {
    const float* p = &rgb.data[i * rgb.channels];
    float* o = &out.data[3 * i];
    static const float kGenerate[3] = {1.f, 0.f, 0.f}, kRefine[3] = {1.f, 0.85f, 0.f};
    const float* tint = nullptr;
    if (trimap.update.data[i] && trimap.generate.data[i]) tint = kGenerate;
    else if (trimap.update.data[i] && trimap.refine.data[i]) tint = kRefine;
    for (int c = 0; c < 3; ++c) {
      if (tint) o[c] = 0.45f * p[c] + 0.55f * tint[c];
      else if (trimap.update.data[i]) o[c] = p[c];
      else o[c] = 0.6f * p[c];  // keep
    }
  }
  return out;
}

}  // namespace texture
