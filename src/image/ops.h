// Image operations with the exact semantics of the libraries the reference calls, so that the
// trimap, the crop and the projection mask reproduce it pixel for pixel:
//   morphology -- cv2.dilate / cv2.erode with np.ones((k, k)) (centre anchor, one iteration,
//                 BORDER_CONSTANT with the morphology default value: pixels outside the image
//                 never shrink an erosion nor grow a dilation);
//   resizing   -- torch.nn.functional.interpolate: legacy 'nearest', 'bilinear' and 'bicubic'
//                 with align_corners=False and no antialiasing;
//   blur       -- the reference's utils.gaussian_blur (normalised Gaussian, zero padding).
// Why hand-written: OpenCV and libtorch's resize kernels are not linked into the image layer
// (libtorch is confined to diffusion/ and one paint file), and each rule is a few lines whose
// float arithmetic must follow the reference exactly (see the comments in ops.cpp).
#pragma once

#include "image/image.h"
#include "image/mask.h"

namespace texture {

// k x k square structuring element, k odd and >= 1 (Error otherwise). O(1) per pixel
// (separable running window counts), whatever k.
Mask dilate(const Mask& mask, int k);
Mask erode(const Mask& mask, int k);

// F.interpolate(mode='nearest') (legacy rule, not 'nearest-exact'): source index
// min(floor(dst * (in / out)), in - 1) with the scale in float32; out == in and out == 2 in
// are the identity and dst >> 1 as in torch.
Image resize_nearest(const Image& image, int width, int height);
Mask resize_nearest(const Mask& mask, int width, int height);
// F.interpolate(mode='bilinear', align_corners=False, antialias=False).
Image resize_bilinear(const Image& image, int width, int height);
// F.interpolate(mode='bicubic', align_corners=False): Keys cubic with a = -0.75, taps clamped
// to the image (no antialiasing, values may overshoot the input range).
Image resize_bicubic(const Image& image, int width, int height);

// utils.gaussian_blur(image, kernel_size, sigma): weights exp(-n^2 / (2 sigma^2)) for
// n = -(k-1)/2 .. (k-1)/2, outer product normalised to sum 1, conv2d with zero padding k/2.
// Applied per channel. kernel_size odd >= 1, sigma > 0.
Image gaussian_blur(const Image& image, int kernel_size, float sigma);

// Conversions between a mask and a one-channel float image (0/1).
Image mask_to_image(const Mask& mask);
// 1 where the value is non-zero (the reference's `x != 0` / `.float()` round trips).
Mask image_to_mask(const Image& image, int channel = 0);

}  // namespace texture
