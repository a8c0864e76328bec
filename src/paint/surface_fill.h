// Colours for the surface no view painted (issue 28): the inside of a vase, under an arm, a
// crevice. Each unpainted texel of the mesh's charts takes the harmonic interpolation of the
// painted texels around it over the surface -- texels are joined to their four atlas
// neighbours in the same chart and, across a UV seam, to the texels on the other side of the
// shared mesh edge -- so a hole continues the colours at its border instead of showing the
// atlas's mean colour. Solved coarse to fine (cascadic multigrid: the texel graph is coarsened
// 2x2 per level within each chart, each level is solved by Jacobi sweeps from the coarser
// level's answer), so the cost is a few sweeps over the holes whatever their size.
#pragma once

#include <cstdint>
#include <vector>

#include "geometry/mesh.h"
#include "image/image.h"

namespace texture {

struct SurfaceFillStats {
  std::size_t filled_texels = 0;       // coloured by the fill
  std::size_t unreachable_texels = 0;  // unpainted texels of charts no painted texel connects to
  int levels = 0;
  double seconds = 0;
};

// Fills, in place, the texels of `atlas` that the mesh's UV triangles touch and `painted` (one
// entry per texel, non-zero = holds real colour) does not mark. Returns one entry per texel, 1
// where the fill wrote a colour. Texels outside the charts, painted texels and unpainted texels
// with no path to a painted one are left as they are. `threads` 0 = all cores. Error when the
// mesh has no UVs or `painted` does not match the atlas.
std::vector<std::uint8_t> fill_from_surface(const Mesh& mesh, Image& atlas, const std::vector<std::uint8_t>& painted,
                                            int threads = 0, SurfaceFillStats* stats = nullptr);

// The atlas finishing that paint, edit and project share: the surface fill above, then
// render/texture_padding.h's fill_and_pad_atlas (padding across chart borders by `gutter`
// texels; the mean painted colour for whatever is left). `filled` (optional) receives the
// surface fill's texel mask.
void finish_atlas(const Mesh& mesh, Image& atlas, const std::vector<std::uint8_t>& painted, int gutter,
                  std::vector<std::uint8_t>* filled = nullptr, SurfaceFillStats* stats = nullptr);

// The fill mask as an image: white where the fill coloured a texel, black elsewhere (RUN/filled.png).
Image fill_mask_image(const std::vector<std::uint8_t>& filled, int width, int height);

}  // namespace texture
