#include "paint/crop.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.h"
#include "image/ops.h"

namespace texture {
namespace {

std::string box_text(const CropBox& b) {
  return "(" + std::to_string(b.min_h) + ", " + std::to_string(b.min_w) + ", " + std::to_string(b.max_h) + ", " +
         std::to_string(b.max_w) + ")";
}

void require_box_inside(const CropBox& b, int w, int h, const char* what) {
  if (b.min_h < 0 || b.min_w < 0 || b.max_h > h || b.max_w > w || b.height() < 1 || b.width() < 1)
    fail(std::string(what) + ": crop box " + box_text(b) + " does not fit a " + std::to_string(w) + "x" +
         std::to_string(h) + " image");
}

// One axis of get_nonzero_region, in float32 like the reference's tensor arithmetic.
void axis_range(int lo, int hi, float size, int dim, int& start_out, int& end_out) {
  const float extent = static_cast<float>(hi - lo + 1);
  const float start = static_cast<float>(lo) - (size - extent) / 2.f;
  const int start_i = std::max(0, static_cast<int>(start));  // int() truncates towards zero
  const float end = static_cast<float>(start_i) + size;
  end_out = std::min(dim, static_cast<int>(end));
  start_out = start_i;
}

}  // namespace

CropBox get_nonzero_region(const Mask& mask, float crop_scale) {
  if (mask.size() != static_cast<std::size_t>(mask.width) * mask.height) fail("crop: mask data does not match its size");
  int min_h = mask.height, max_h = -1, min_w = mask.width, max_w = -1;
  for (int y = 0; y < mask.height; ++y)
    for (int x = 0; x < mask.width; ++x)
      if (mask.at(x, y)) {
        min_h = std::min(min_h, y);
        max_h = std::max(max_h, y);
        min_w = std::min(min_w, x);
        max_w = std::max(max_w, x);
      }
  if (max_h < 0) fail("crop: the object mask is empty (the mesh is out of frame)");
  const int extent = std::max(max_h - min_h + 1, max_w - min_w + 1);
  const float size = static_cast<float>(extent) * crop_scale;
  CropBox b;
  axis_range(min_h, max_h, size, mask.height, b.min_h, b.max_h);
  axis_range(min_w, max_w, size, mask.width, b.min_w, b.max_w);
  if (b.height() < 1 || b.width() < 1) fail("crop: empty crop box " + box_text(b));
  return b;
}

Image crop(const Image& image, const CropBox& box) {
  require_box_inside(box, image.width, image.height, "crop");
  Image out(box.width(), box.height(), image.channels);
  for (int y = 0; y < box.height(); ++y)
    std::copy_n(&image.data[image.index(box.min_w, box.min_h + y)], static_cast<std::size_t>(box.width()) * image.channels,
                &out.data[out.index(0, y)]);
  return out;
}

Mask crop(const Mask& mask, const CropBox& box) {
  require_box_inside(box, mask.width, mask.height, "crop");
  Mask out(box.width(), box.height());
  for (int y = 0; y < box.height(); ++y)
    std::copy_n(&mask.data[mask.index(box.min_w, box.min_h + y)], box.width(), &out.data[out.index(0, y)]);
  return out;
}

Image paste_output(const Image& render, const Image& output, const CropBox& box) {
  require_box_inside(box, render.width, render.height, "paste");
  if (output.channels != render.channels) fail("paste: the output and the render have different channel counts");
  const Image resized = resize_bilinear(output, box.width(), box.height());
  Image out = render;
  for (int y = 0; y < box.height(); ++y)
    std::copy_n(&resized.data[resized.index(0, y)], static_cast<std::size_t>(box.width()) * render.channels,
                &out.data[out.index(box.min_w, box.min_h + y)]);
  return out;
}

}  // namespace texture
