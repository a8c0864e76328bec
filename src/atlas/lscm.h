// Least squares conformal maps (Levy, Petitjean, Ray, Maillot 2002): the flattening of a
// chart that is as close to conformal as possible, from one sparse linear solve (Eigen's
// SimplicialLDLT on the normal equations), with two far-apart border vertices pinned.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace texture::atlas {

// One chart as its own triangle mesh: vertices are split wherever the chart's faces do not
// share an edge around them (seams, non-manifold vertices), so the chart is a single sheet.
struct ChartMesh {
  std::vector<Eigen::Vector3d> positions;
  std::vector<Eigen::Vector3i> triangles;
};

// Fills `uv` (one per chart vertex). Returns false when the solve fails or gives non-finite
// coordinates (the caller then splits the chart).
bool lscm_flatten(const ChartMesh& chart, std::vector<Eigen::Vector2d>* uv);

// Distortion of a flattened chart, measured as atlas_check.py does for a whole atlas but with the
// chart's own area normalisation (2D area scaled to the 3D area).
struct ChartDistortion {
  double stretch_l2 = 0;  // Sander et al. 2001 area-weighted L2 stretch, 1 = isometric
  int flipped = 0;        // faces whose orientation disagrees with the chart's majority
  double area_3d = 0;
  double area_2d = 0;     // before normalisation
  int orientation = 1;    // +1 / -1: the majority orientation
};
ChartDistortion measure_chart(const ChartMesh& chart, const std::vector<Eigen::Vector2d>& uv);

// |total Gaussian curvature| (sum of angle defects) over the chart's interior vertices, and
// whether the chart has a border at all. A closed chart cannot be flattened, and one with a
// large net curvature (a spherical cap of half-angle t holds 2 pi (1 - cos t)) cannot be
// flattened conformally without large area distortion, so the caller splits those without
// trying. Signed: the bumps and dents of a scanned surface cancel, as they do for stretch.
double interior_total_curvature(const ChartMesh& chart, bool* has_border);

// True when two border edges of the flattened chart cross (the chart overlaps itself even
// though no face is folded, e.g. a spiral). Uniform grid over the border edges.
bool border_self_intersects(const ChartMesh& chart, const std::vector<Eigen::Vector2d>& uv);

// Singular values (largest, smallest) of the Jacobian of the map from a UV triangle s1 s2 s3
// to its 3D triangle q1 q2 q3 (Sander et al. 2001). Returns false for a zero-area UV triangle.
bool stretch_singular_values(const Eigen::Vector3d& q1, const Eigen::Vector3d& q2, const Eigen::Vector3d& q3,
                             const Eigen::Vector2d& s1, const Eigen::Vector2d& s2, const Eigen::Vector2d& s3,
                             double* gmax, double* gmin);

}  // namespace texture::atlas
