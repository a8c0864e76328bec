// Moving the project's images (HWC float / 0-1 masks) in and out of torch's [1, C, H, W]
// layout, for every caller that feeds the networks (painting, training).
#pragma once

#include <ATen/Tensor.h>

#include "image/image.h"
#include "image/mask.h"

namespace texture::diffusion {

at::Tensor image_to_tensor(const Image& image);  // HWC -> [1, C, H, W] float32, a contiguous copy
at::Tensor mask_to_tensor(const Mask& mask);     // -> [1, 1, H, W] float32 of 0 / 1
Image tensor_to_image(const at::Tensor& t);      // [1, C, H, W] (any float dtype) -> HWC float

}  // namespace texture::diffusion
