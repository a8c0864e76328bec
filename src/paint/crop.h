// The crop around the object (METHOD.md s4.3): the reference's utils.get_nonzero_region box,
// cropping images and masks to it, and pasting the diffusion output back into the render
// (paint_viewpoint's bilinear resize to the crop and slice assignment).
#pragma once

#include "image/image.h"
#include "image/mask.h"

namespace texture {

// Rows [min_h, max_h) and columns [min_w, max_w) (max exclusive, as Python slices).
struct CropBox {
  int min_h = 0, min_w = 0, max_h = 0, max_w = 0;
  int height() const { return max_h - min_h; }
  int width() const { return max_w - min_w; }
};

// get_nonzero_region(mask): size = float32(max(h, w)) * float32(crop_scale), start = min -
// (size - extent) / 2 in float32, truncated towards zero, clamped at 0; end = min(dim,
// int(start + size)). Near a border the box is shifted and clipped (not square), and the
// truncation can drop the object's last row / column, exactly as the reference. Error for an
// empty mask (the reference fails on it too) or an empty box.
CropBox get_nonzero_region(const Mask& mask, float crop_scale);

Image crop(const Image& image, const CropBox& box);
Mask crop(const Mask& mask, const CropBox& box);

// paint_viewpoint's paste: `render` with the box replaced by `output` resized bilinearly
// (align_corners=False) to the box size.
Image paste_output(const Image& render, const Image& output, const CropBox& box);

}  // namespace texture
