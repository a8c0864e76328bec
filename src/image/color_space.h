// The sRGB transfer function (IEC 61966-2-1). Images hold sRGB-encoded values as they are in
// their files; glTF's COLOR_0 vertex attribute is linear, so the GLB writer and reader convert.
#pragma once

#include <cmath>

namespace texture {

inline float srgb_to_linear(float v) {
  return v <= 0.04045f ? v / 12.92f : static_cast<float>(std::pow((v + 0.055) / 1.055, 2.4));
}

inline float linear_to_srgb(float v) {
  return v <= 0.0031308f ? v * 12.92f : static_cast<float>(1.055 * std::pow(v, 1.0 / 2.4) - 0.055);
}

}  // namespace texture
