// Quality of a mesh's UV atlas, measured exactly as tests/tools/atlas_check.py does (the
// project's independent checker), so that `texture unwrap` reports the numbers it checks.
#pragma once

#include "atlas/unwrap.h"
#include "geometry/mesh.h"

namespace texture::atlas {

// Charts (faces joined through shared UV edges), fold-overs (faces against their chart's
// majority orientation), Sander's L2 stretch with the atlas area normalised to the 3D area,
// the 99th percentile of the per-face largest singular value, and texel-centre coverage at
// `resolution`^2 (utilisation, and overlap = texels under 2+ faces / covered texels).
// `seconds` is left at 0. Throws Error when the mesh has no UVs.
UnwrapStats measure_atlas(const Mesh& mesh, int resolution);

// Fraction of UV coordinates (used by some face) outside [0,1] (with atlas_check.py's 1e-6 slack).
double uv_out_of_range(const Mesh& mesh);

}  // namespace texture::atlas
