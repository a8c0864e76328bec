#include "paint/checkerboard.h"

#include "core/error.h"
#include "image/ops.h"

namespace texture {

Mask generate_checkerboard(const Mask& update_inner, const Mask& refine_inner, const Mask& generate_inner, int cells,
                           int size) {
  if (cells < 1 || size < 1) fail("checkerboard: cells and size must be positive");
  const int w = update_inner.width, h = update_inner.height;
  if (refine_inner.width != w || refine_inner.height != h || generate_inner.width != w || generate_inner.height != h)
    fail("checkerboard: the update, refine and generate masks must have the same size");
  if (w < 1 || h < 1) fail("checkerboard: empty masks");
  Mask board(cells, cells);
  for (int y = 0; y < cells; ++y)
    for (int x = 0; x < cells; ++x) board.at(x, y) = (x + y) % 2;
  const Mask board_big = resize_nearest(board, size, size);
  Mask only_old(w, h);
  for (std::size_t i = 0; i < only_old.size(); ++i)
    only_old.data[i] = refine_inner.data[i] == 1 && generate_inner.data[i] == 0;
  const Mask only_old_big = resize_nearest(only_old, size, size);
  Mask out = resize_nearest(update_inner, size, size);
  for (std::size_t i = 0; i < out.size(); ++i)
    if (only_old_big.data[i]) out.data[i] = board_big.data[i];
  return out;
}

}  // namespace texture
