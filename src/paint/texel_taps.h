// The linear map from atlas texels to rendered pixels. For a fixed rasterisation a pixel's
// colour is a fixed combination of at most four texels (the bilinear footprint of its UV), so
// the projection back to the atlas is a linear least-squares problem (paint/projection.h).
// The weights and the order of the sum are those of torch's CPU grid_sample (vectorised
// bilinear kernel, align_corners=False, padding 'border') on kaolin's grid
// (2 clamp(u) - 1, -(2 clamp(v) - 1)), so a render from the taps reproduces the reference's
// texture_mapping to float32 rounding.
#pragma once

#include <cstdint>

#include "image/image.h"
#include "render/raster_frame.h"

namespace texture {

// Corners in grid_sample's order: north-west, north-east, south-west, south-east. A corner
// outside the texture (the clamped last row / column) has index -1 and contributes nothing.
struct TexelTaps {
  std::int32_t index[4];  // y * width + x, or -1
  float weight[4];
};

TexelTaps texel_taps(float u, float v, int tex_width, int tex_height);

// fma(se, w_se, fma(sw, w_sw, fma(ne, w_ne, nw * w_nw))) for every channel (out: texture.channels),
// bit-identical to torch's CPU grid_sample (AVX2 kernel).
void sample_taps(const Image& texture, const TexelTaps& taps, float* out);

// TexturedMeshModel.render on a fixed frame: the texture sampled at each object pixel and
// `background` (same size, >= channels of the texture; nullptr = black) elsewhere; clamped to
// [0, 1] when `clamp` (colour renders; the meta render is not clamped).
Image render_from_frame(const RasterFrame& frame, const Image& texture, const Image* background, bool clamp);

}  // namespace texture
