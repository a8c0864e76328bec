#include "paint/depth_prep.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "image/ops.h"

namespace texture {

Image prepare_depth(const Image& depth_crop, int latent_size) {
  if (depth_crop.channels != 1) fail("depth preparation: the depth crop must have one channel");
  Image d = resize_bicubic(depth_crop, latent_size, latent_size);
  float lo = d.data[0], hi = d.data[0];
  for (float v : d.data) {
    if (!std::isfinite(v)) fail("depth preparation: the depth crop holds a non-finite value");
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  const float range = hi - lo;
  // A constant crop (up to the rounding of the bicubic weights) has no shape to condition on;
  // the reference would divide by (nearly) zero and feed NaN or noise to the UNet.
  if (!(range > 1e-6f)) fail("depth preparation: the depth crop is constant (nothing to condition on)");
  // 2.0 * (d - min) / (max - min) - 1.0, evaluated in that order in float32.
  for (float& v : d.data) v = 2.f * (v - lo) / range - 1.f;
  return d;
}

}  // namespace texture
