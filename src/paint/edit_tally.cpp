#include "paint/edit_tally.h"

#include "core/error.h"
#include "paint/texel_taps.h"

namespace texture {

void mark_edits_refined(const RasterFrame& frame, const Mask& repainted, const Image& weights, Image& meta) {
  if (meta.channels < 3) fail("edit tally: the meta-texture needs 3 channels");
  if (repainted.size() != frame.pixels() || weights.data.size() != frame.pixels())
    fail("edit tally: the masks do not match the frame");
  for (std::size_t i = 0; i < frame.pixels(); ++i) {
    if (!frame.mask[i] || !repainted.data[i] || !(weights.data[i] > 0.f)) continue;
    const TexelTaps taps = texel_taps(frame.uv[2 * i], frame.uv[2 * i + 1], meta.width, meta.height);
    for (int k = 0; k < 4; ++k)
      if (taps.index[k] >= 0 && taps.weight[k] > 0.f)
        meta.data[static_cast<std::size_t>(taps.index[k]) * meta.channels + 2] = 0.f;
  }
}

EditTally tally_edits(const Image& meta) {
  EditTally t;
  if (meta.channels < 3) return t;
  const std::size_t n = static_cast<std::size_t>(meta.width) * meta.height;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(meta.data[i * meta.channels + 1] > 0.f)) continue;
    ++t.edited;
    t.pending += meta.data[i * meta.channels + 2] > 0.f;
  }
  return t;
}

}  // namespace texture
