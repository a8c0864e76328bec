// Which edited texels scribble editing has refined (METHOD.md s6). Meta-texture
// channel 1 marks the texels the user changed; channel 2 starts equal to it and
// is cleared on the texels a view repaints, so after the run "edited but still
// pending" are the texels no view could refine (unseen, or only seen at z <
// trimap.edit_min_z), and a run that refined none of them can say so instead of
// returning the input unchanged.
#pragma once

#include <cstddef>

#include "image/image.h"
#include "image/mask.h"
#include "render/raster_frame.h"

namespace texture {

// Clears meta channel 2 on every texel read (bilinear taps with a non-zero
// weight) by a pixel of `repainted` whose projection weight is above zero.
void mark_edits_refined(const RasterFrame& frame, const Mask& repainted, const Image& weights, Image& meta);

struct EditTally {
  std::size_t edited = 0;   // meta channel 1 set
  std::size_t pending = 0;  // edited and channel 2 still set
  std::size_t refined() const { return edited - pending; }
};
EditTally tally_edits(const Image& meta);

}  // namespace texture
