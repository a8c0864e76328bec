// Images in memory: float32, interleaved channels, row-major, row 0 at the top.
// Colour convention (used everywhere): files on disk are 8-bit sRGB-encoded; in memory the
// same encoded values are stored as floats in [0, 1] (value / 255), with no linearisation --
// Stable Diffusion and the reference code work on encoded values too.
#pragma once

#include <cstddef>
#include <vector>

namespace texture {

struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<float> data;  // size width * height * channels

  Image() = default;
  Image(int w, int h, int c, float fill = 0.f)
      : width(w), height(h), channels(c), data(static_cast<size_t>(w) * h * c, fill) {}

  bool empty() const { return data.empty(); }
  size_t index(int x, int y, int c = 0) const {
    return (static_cast<size_t>(y) * width + x) * channels + c;
  }
  float& at(int x, int y, int c = 0) { return data[index(x, y, c)]; }
  float at(int x, int y, int c = 0) const { return data[index(x, y, c)]; }
};

}  // namespace texture
