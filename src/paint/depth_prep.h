// The depth conditioning of the depth UNet (METHOD.md s4.3), as img2img_step prepares it:
// bicubic resize of the depth crop to the latent size, then one global min-max over the
// whole tensor to [-1, 1] (background and bicubic overshoot included, so the background lands
// near -0.8, not -1 -- a reference quirk kept for parity, see docs/REFERENCE_PARITY.md).
#pragma once

#include "image/image.h"

namespace texture {

// `depth_crop`: one channel. Error when the resized depth is constant (range <= 1e-6; the
// reference would divide by zero and feed NaN to the UNet).
Image prepare_depth(const Image& depth_crop, int latent_size);

}  // namespace texture
