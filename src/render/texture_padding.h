// The atlas after the last view (METHOD.md s4.6 and s8): never-painted texels are filled and
// painted texels are padded outward across chart borders, so that bilinear and mip-mapped
// lookups near a seam never pull in the sentinel colour or the empty atlas background.
#pragma once

#include <cstdint>
#include <vector>

#include "geometry/mesh.h"
#include "image/image.h"

namespace texture {

// `painted` has one entry per texel (row-major, like the image), non-zero = holds real
// colour. First every unpainted texel within Euclidean distance `gutter` (in texels) of a
// painted texel takes the colour of its nearest painted texel (exact Euclidean feature
// transform; among equally near texels one is chosen deterministically); then every texel still unpainted takes
// the mean painted colour (the reference's change_default_to_median, which is a mean).
// Painted texels are never changed. With no painted texel at all the atlas is left as is.
// Error when `painted` does not match the atlas size or gutter < 0.
void fill_and_pad_atlas(Image& atlas, const std::vector<std::uint8_t>& painted, int gutter);

// Which texels of a texture_size x texture_size atlas the mesh's UV triangles touch (1) --
// conservatively: a texel counts when its square overlaps a UV triangle, since a bilinear
// lookup inside the triangle reads it. Row 0 is v = 1 (the image convention of
// texture_sampling.h). Error when the mesh has no UVs or texture_size < 1.
std::vector<std::uint8_t> chart_coverage(const Mesh& mesh, int texture_size);

}  // namespace texture
