// Procedural images shared by the painting and editing tests.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "image/image.h"

namespace texture::test {

// A smooth n x n RGB atlas far from the sentinel colour (blue 0.3 vs 0.8: L1 >= 0.5), so that
// no texel reads as unpainted and every change a run makes is its own.
inline Image gradient_atlas(int n) {
  Image a(n, n, 3);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      float* p = &a.data[(static_cast<std::size_t>(y) * n + x) * 3];
      p[0] = 0.2f + 0.6f * static_cast<float>(x) / static_cast<float>(n - 1);
      p[1] = 0.3f + 0.5f * static_cast<float>(y) / static_cast<float>(n - 1);
      p[2] = 0.3f;
    }
  return a;
}

// The largest channel difference of RGB images a and b at texel (x, y).
inline float texel_diff(const Image& a, const Image& b, int x, int y) {
  float d = 0.f;
  for (int c = 0; c < 3; ++c) {
    const std::size_t i = (static_cast<std::size_t>(y) * a.width + x) * 3 + c;
    d = std::max(d, std::fabs(a.data[i] - b.data[i]));
  }
  return d;
}

}  // namespace texture::test
