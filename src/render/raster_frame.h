// What one rasterised view holds per pixel: everything the trimap, the colour render and the
// projection back to the atlas need. Produced by render/rasterizer.h; also built from stored
// render caches (the reference fixtures) by the parity code, so it is plain data.
#pragma once

#include <cstdint>
#include <vector>

namespace texture {

struct RasterFrame {
  int width = 0;
  int height = 0;
  // Row-major, row 0 at the top of the image, x to the right (camera_check.py's convention).
  std::vector<std::int32_t> face_id;  // -1 = background
  std::vector<float> barycentric;     // 3 per pixel (weights of the face's corners 0, 1, 2)
  std::vector<float> uv;              // 2 per pixel, OBJ convention (v up); 0 on background
  std::vector<float> depth;           // normalised as the reference: 0 background, object [0.5, 1], 1 nearest
  std::vector<float> view_depth;      // camera-space distance along the view axis; 0 on background
  std::vector<float> normal_z;        // z of the camera-space face normal (toward the camera > 0), unclamped
  std::vector<std::uint8_t> mask;     // 1 = object

  std::size_t pixels() const { return static_cast<std::size_t>(width) * height; }
  bool object(std::size_t i) const { return mask[i] != 0; }
};

}  // namespace texture
