#include "pipeline/visuals.h"

#include <algorithm>

#include "core/error.h"

namespace texture {

Image grey_image(const std::vector<float>& values, int width, int height) {
  if (values.size() != static_cast<size_t>(width) * height) fail("grey_image: size mismatch");
  Image out(width, height, 3);
  for (size_t i = 0; i < values.size(); ++i)
    for (int c = 0; c < 3; ++c) out.data[i * 3 + c] = std::clamp(values[i], 0.f, 1.f);
  return out;
}

Image horizontal_strip(const std::vector<Image>& frames) {
  if (frames.empty()) fail("horizontal_strip: no frames");
  const int w = frames[0].width, h = frames[0].height, ch = frames[0].channels;
  Image out(w * static_cast<int>(frames.size()), h, ch);
  for (size_t f = 0; f < frames.size(); ++f) {
    if (frames[f].width != w || frames[f].height != h || frames[f].channels != ch)
      fail("horizontal_strip: frames differ in size");
    for (int y = 0; y < h; ++y)
      std::copy_n(&frames[f].data[frames[f].index(0, y)], static_cast<size_t>(w) * ch,
                  &out.data[out.index(static_cast<int>(f) * w, y)]);
  }
  return out;
}

}  // namespace texture
