// How much of the surface the views have seen (issue 18). The surface is
// represented by fixed, area-weighted samples (at least one per face, more on
// large faces, low-discrepancy points inside each triangle); a sample is seen
// by a view when one of the four pixel centres around its projection shows its
// own face, or a face on the same side of the surface at its depth (within a
// slope-scaled depth bias, as shadow maps do), so occlusion counts at the
// render resolution (to within a pixel: the projection's bilinear taps reach
// that far). Why samples rather than whole faces: a large face half hidden
// behind another counts half, the union over several views of partly seen faces
// is exact, and a face smaller than a pixel is still judged by the z-buffer.
//
// Per sample the state is unseen, grazing (every view that saw it had |cos(face
// normal, view axis)| < grazing_cos, the z-normal of METHOD.md s4.2) or well
// seen. |cos|: an open mesh seen from its inner side is painted as well as from
// the outer one.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "geometry/mesh.h"
#include "render/camera.h"
#include "render/raster_frame.h"

namespace texture {

struct SurfaceSamples {
  std::vector<Eigen::Vector3f> position;
  std::vector<Eigen::Vector2f> uv;  // (0, 0) when the mesh has no UVs
  std::vector<std::int32_t> face;
  std::vector<float> weight;                 // area share of the whole surface (sums to 1)
  std::vector<Eigen::Vector3f> face_normal;  // per face, unit (zero for degenerate faces)
  std::size_t size() const { return position.size(); }
};

// About `target` samples (never fewer than one per face). Deterministic.
SurfaceSamples sample_surface(const Mesh &mesh, int target);

// Which samples one view sees: one bit per sample for "seen", one for "seen
// well" (|cos| >= grazing_cos), one for "seen face-on" (|cos| >= face_on_cos).
// `frame` is the rasterisation of `mesh` by `camera`.
struct SampleVisibility {
  std::vector<std::uint64_t> seen;
  std::vector<std::uint64_t> well;
  std::vector<std::uint64_t> face_on;
  bool test(const std::vector<std::uint64_t> &bits, std::size_t i) const { return (bits[i >> 6] >> (i & 63)) & 1u; }
};
SampleVisibility visible_samples(const SurfaceSamples &samples, const Camera &camera, const RasterFrame &frame,
                                 float grazing_cos, float face_on_cos = 0.866f);

// The running coverage of a set of views, over the whole surface or a region of
// it (editing: the scribbled texels). Fractions are of the region's area.
class SurfaceCoverage {
 public:
  enum State : std::uint8_t { unseen = 0, grazing = 1, well_seen = 2 };

  // `region`: per-sample weight multiplier in [0, 1] (empty = everything).
  SurfaceCoverage(const SurfaceSamples &samples, std::vector<float> region = {});

  // Adds one view; returns the area fraction (of the region) it newly saw.
  double add(const SampleVisibility &view);
  // What adding `view` would gain: newly seen area (scored 1 if well seen, 1 -
  // grazing_weight if grazing) plus grazing area it sees well (scored
  // grazing_weight); area not yet well seen that it sees face-on scores
  // face_on_weight more (of two views that cure the same area, the one that
  // sees it best).
  double gain(const SampleVisibility &view, double grazing_weight, double face_on_weight = 0) const;

  double unseen_fraction() const;
  double grazing_fraction() const;
  double region_area() const { return region_total_; }  // share of the whole surface
  const std::vector<std::uint8_t> &states() const { return state_; }

 private:
  std::vector<float> weight_;  // sample weight x region, normalised to sum 1 (all 0 if empty)
  double region_total_ = 0;
  std::vector<std::uint8_t> state_;
};

}  // namespace texture
