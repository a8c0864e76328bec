#include "paint/texel_taps.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace texture {
namespace {

// grid_sample's border-mode location: unnormalise ((g + 1) * size / 2 - 0.5), clip to
// [0, size - 1]. torch 1.13's CPU kernel (the AVX2 build the reference and this project run)
// evaluates the multiply-add fused, and so does this: the renders are then bit-identical to
// the reference's, which the Adam path needs (exact-zero residuals, see projection_adam.h).
// NaN is sent to 0 (torch would propagate it; an index must never be computed from one).
float grid_location(float g, int size) {
  const float x = std::fma(g + 1.f, static_cast<float>(size) / 2.f, -0.5f);
  if (!(x > 0.f)) return 0.f;
  return std::min(static_cast<float>(size - 1), x);
}

float clamp01(float v) { return std::isnan(v) ? 0.f : std::min(std::max(v, 0.f), 1.f); }

}  // namespace

TexelTaps texel_taps(float u, float v, int tex_width, int tex_height) {
  const float gx = clamp01(u) * 2.f - 1.f;
  const float gy = -(clamp01(v) * 2.f - 1.f);
  const float x = grid_location(gx, tex_width);
  const float y = grid_location(gy, tex_height);
  const float xw = std::floor(x), yn = std::floor(y);
  const float w = x - xw, e = 1.f - w;
  const float n = y - yn, s = 1.f - n;
  const int ix = static_cast<int>(xw), iy = static_cast<int>(yn);
  const bool east_in = ix + 1 < tex_width, south_in = iy + 1 < tex_height;
  TexelTaps t;
  t.index[0] = iy * tex_width + ix;
  t.index[1] = east_in ? iy * tex_width + ix + 1 : -1;
  t.index[2] = south_in ? (iy + 1) * tex_width + ix : -1;
  t.index[3] = east_in && south_in ? (iy + 1) * tex_width + ix + 1 : -1;
  t.weight[0] = s * e;
  t.weight[1] = s * w;
  t.weight[2] = n * e;
  t.weight[3] = n * w;
  return t;
}

void sample_taps(const Image& texture, const TexelTaps& taps, float* out) {
  const int c = texture.channels;
  for (int ch = 0; ch < c; ++ch) {
    float acc = 0.f;
    for (int k = 0; k < 4; ++k) {
      const float val = taps.index[k] >= 0 ? texture.data[static_cast<std::size_t>(taps.index[k]) * c + ch] : 0.f;
      acc = (k == 0) ? val * taps.weight[0] : std::fma(val, taps.weight[k], acc);  // fused, as torch
    }
    out[ch] = acc;
  }
}

Image render_from_frame(const RasterFrame& frame, const Image& texture, const Image* background, bool clamp) {
  if (frame.uv.size() != 2 * frame.pixels() || frame.mask.size() != frame.pixels())
    fail("render: the frame has no UVs (the mesh needs a UV atlas)");
  if (texture.width < 1 || texture.height < 1 || texture.channels < 1) fail("render: empty texture");
  const int c = texture.channels;
  if (background && (background->width != frame.width || background->height != frame.height || background->channels < c))
    fail("render: the background does not match the frame");
  Image out(frame.width, frame.height, c);
  for (std::size_t i = 0; i < frame.pixels(); ++i) {
    float* o = &out.data[i * c];
    if (frame.mask[i]) {
      sample_taps(texture, texel_taps(frame.uv[2 * i], frame.uv[2 * i + 1], texture.width, texture.height), o);
    } else {
      for (int ch = 0; ch < c; ++ch) o[ch] = background ? background->data[i * background->channels + ch] : 0.f;
    }
    if (clamp)
      for (int ch = 0; ch < c; ++ch) o[ch] = std::min(std::max(o[ch], 0.f), 1.f);
  }
  return out;
}

}  // namespace texture
