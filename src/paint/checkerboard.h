// The refine mask of the sampling loop (METHOD.md s4.4): TEXTure.generate_checkerboard
// (trainer.py:404). The crop's update mask at the diffusion image size, where pixels that are
// only refined (refine and not generate) take a checkerboard instead.
#pragma once

#include "image/mask.h"

namespace texture {

// `cells` x `cells` board (1 where row + col is odd) and the crop masks, all resized to
// `size` x `size` with torch's legacy nearest rule; only_old = refine & !generate is taken at
// crop resolution before resizing, as the reference. The three masks must have one size.
Mask generate_checkerboard(const Mask& update_inner, const Mask& refine_inner, const Mask& generate_inner, int cells,
                           int size);

}  // namespace texture
