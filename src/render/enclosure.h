// The surface no camera outside the mesh can see (issue 28): the inside of a vase, a closed
// cavity, the floor of a deep crevice. Eyes are placed over spheres around the mesh (Fibonacci
// directions at several multiples of the bounding sphere's radius), each with a field of view
// that holds the whole bounding sphere, so every surface point visible from that eye is in its
// frame whatever it looks at: aiming elsewhere could not see more. A sample is visible when
// some eye sees it (render/coverage.h's test, at any angle); the rest is enclosed. Coverage
// fractions are then of the visible surface, and the enclosed part is left to the surface fill
// (paint/surface_fill.h).
#pragma once

#include <vector>

#include "core/method_config.h"
#include "geometry/mesh.h"
#include "render/coverage.h"

namespace texture {

struct OutsideVisibility {
  std::vector<float> visible;     // per sample: 1 seen by some outside eye, 0 enclosed
  double enclosed_fraction = 0;   // area share of the enclosed samples
  int directions = 0;             // eye directions per distance
  std::vector<float> distances;   // multiples of the bounding sphere's radius
  int render_size = 0;
  double seconds = 0;
  int cameras() const { return directions * static_cast<int>(distances.size()); }
};

// With config.enclosure_directions = 0 every sample counts as visible. Errors: a distance
// <= 1 (the eye inside the sphere) or > 100, a render size outside [16, 4096].
OutsideVisibility outside_visibility(const Mesh& mesh, const SurfaceSamples& samples, const CoverageConfig& config);

}  // namespace texture
