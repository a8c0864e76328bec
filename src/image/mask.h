// Binary masks (trimap regions, object masks, loss supports): one byte per pixel, 0 or 1,
// row-major with row 0 at the top, the same layout as a one-channel Image.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace texture {

struct Mask {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> data;  // width * height values, each 0 or 1

  Mask() = default;
  Mask(int w, int h, std::uint8_t fill = 0)
      : width(w), height(h), data(static_cast<std::size_t>(w) * h, fill) {}

  bool empty() const { return data.empty(); }
  std::size_t size() const { return data.size(); }
  std::size_t index(int x, int y) const { return static_cast<std::size_t>(y) * width + x; }
  std::uint8_t& at(int x, int y) { return data[index(x, y)]; }
  std::uint8_t at(int x, int y) const { return data[index(x, y)]; }
  std::size_t count() const {
    std::size_t n = 0;
    for (auto v : data) n += v != 0;
    return n;
  }
};

}  // namespace texture
