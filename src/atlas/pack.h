// Atlas packing: every chart keeps one common texel density (so stretch does not vary from
// chart to chart), is turned to its minimum-area bounding box, rasterised conservatively at
// texel resolution from its border (the cost follows the atlas resolution, not the chart's
// triangle count), dilated by the gutter, and placed bottom-left first fit in one of four
// quarter turns into an occupancy grid that keeps, per texel, the free run to its right and the
// largest free square above-right of it (so most positions are ruled out without looking at
// the footprint, and the search grows with the chart count, not with its square). The common
// density is the largest for which everything fits, found by bisection.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace texture::atlas {

struct PackChart {
  std::vector<Eigen::Vector2d> points;  // flattened chart, 2D area equal to its 3D area
  std::vector<Eigen::Vector3i> triangles;
};

struct PackResult {
  double texels_per_unit = 0;  // the common scale from 3D length to texels
  int gutter = 0;              // the gutter used (smaller than asked only if nothing else fit)
};

// Replaces every chart's points with atlas UVs in [0,1]^2. Charts never share a texel, and
// their conservative texel footprints are at least `gutter` texels apart. A chart whose
// triangles all turn the same way is taken to be flat without self-overlap (unwrap's charts
// are) and is rasterised from its border; other charts triangle by triangle. Throws Error when
// the charts cannot fit even with no gutter (more charts than texels).
PackResult pack_charts(std::vector<PackChart>& charts, int resolution, int gutter);

// The rotation angle (radians) that turns the points' minimum-area bounding rectangle
// axis-aligned (rotating calipers over the convex hull).
double min_area_box_angle(const std::vector<Eigen::Vector2d>& points);

}  // namespace texture::atlas
