// Coverage of a painting's views and the automatic extra views (`--views auto`,
// issue 18). The planner is told every painted view with its raster frame (at
// camera.render_size) and keeps the coverage (render/coverage.h). In auto mode,
// once the fixed schedule is painted, it proposes the next view: of a candidate
// set (Fibonacci directions over the sphere at each radius of the schedule,
// looking at camera.look_at like every orbit view), the one whose view would
// gain most (still-unseen area, then grazing area it sees well: weighted toward
// the unseen), until both fractions are under their targets,
// coverage.max_extra_views views were added, or no candidate gains
// coverage.min_view_gain (a closed cavity no outside camera sees). Candidates
// are rasterised once, at coverage.selection_render_size, when first needed.
// The chosen candidate is then refined by a compass search (coverage.
// refine_rings rings of 6 directions around it, each half as wide as the
// last): a narrow opening is seen fully only from within a few degrees of its
// axis, finer than the candidates' spacing (25 degrees for 64).
// Everything is a function of the mesh, the config and the views so far: a
// resumed run re-derives the same extra views by recording its painted views
// again.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/method_config.h"
#include "geometry/mesh.h"
#include "image/image.h"
#include "render/coverage.h"
#include "render/enclosure.h"
#include "render/raster_frame.h"

namespace texture {

struct CoverageStep {
  int index = 0;
  ViewSpec view;
  std::string direction;
  bool extra = false;            // chosen by the planner (not in camera.views)
  double new_area_fraction = 0;  // of the visible surface (render/enclosure.h), first seen by this view
  double unseen_fraction = 0;    // of the visible surface, after this view
  double grazing_fraction = 0;
  // The same over the planner's region (editing: the scribbled texels); equal
  // to the above when the region is the whole surface.
  double region_unseen_fraction = 0;
  double region_grazing_fraction = 0;
};

class ViewPlanner {
 public:
  // `mesh`: normalised (as painted), kept by reference. `region`: per-sample
  // weights over planner.samples() that restrict selection and stopping (empty
  // = the whole surface); build it with region_from_texel_mask.
  ViewPlanner(const Mesh &mesh, const MethodConfig &config);
  void set_region(std::vector<float> region);

  bool auto_views() const { return config_.coverage.views == "auto"; }
  const SurfaceSamples &samples() const { return samples_; }

  // View number steps().size() was painted; `frame` is its rasterisation at
  // camera.render_size.
  void record(const ViewSpec &view, const RasterFrame &frame);
  // Rasterises the view itself (a resumed run's painted views, `texture
  // views`).
  void record(const ViewSpec &view);

  // Auto mode, after every view of camera.views was recorded: the next extra
  // view, or none (stop_reason() says why). Fixed mode: always none.
  std::optional<ViewSpec> next_extra_view();
  const std::string &stop_reason() const { return stop_reason_; }

  const std::vector<CoverageStep> &steps() const { return steps_; }
  double unseen_fraction() const { return whole_.unseen_fraction(); }
  double grazing_fraction() const { return whole_.grazing_fraction(); }
  const SurfaceCoverage &coverage() const { return whole_; }  // per-sample states
  // The surface no outside camera sees (issue 28); the fractions above are of the rest.
  double enclosed_fraction() const { return outside_.enclosed_fraction; }
  const OutsideVisibility &outside() const { return outside_; }
  bool has_region() const { return region_.has_value(); }
  double region_area_fraction() const { return region_ ? region_->region_area() : 1.0; }

  // Seconds spent measuring recorded views and choosing extra views (for the
  // benchmark).
  double measure_seconds() const { return measure_s_; }
  double selection_seconds() const { return selection_s_; }
  std::size_t candidate_count() const { return candidates_.size(); }

 private:
  void build_candidates();
  SampleVisibility selection_visibility(const ViewSpec &view) const;
  ViewSpec refine(const ViewSpec &start, double start_unseen_gain);
  const SurfaceCoverage &target_coverage() const { return region_ ? *region_ : whole_; }

  const Mesh &mesh_;
  MethodConfig config_;
  SurfaceSamples samples_;
  OutsideVisibility outside_;
  SurfaceCoverage whole_;  // over the visible surface
  std::optional<SurfaceCoverage> region_;
  std::vector<CoverageStep> steps_;
  struct Candidate {
    ViewSpec view;
    SampleVisibility visibility;
    bool used = false;
  };
  std::vector<Candidate> candidates_;
  bool candidates_built_ = false;
  float nearest_radius_ = 1.f;  // of the candidates: renders at selection_render_size
  int extra_views_ = 0;
  std::string stop_reason_;
  double measure_s_ = 0, selection_s_ = 0;
};

// The candidate directions: `count` Fibonacci points over the sphere as
// (azimuth, polar) in degrees, rounded to 0.1 degree, at each distinct radius
// of `schedule`.
std::vector<ViewSpec> candidate_views(const std::vector<ViewSpec> &schedule, int count,
                                      const std::vector<float> &distances = {1.f});

// Per-sample region weights from a texel mask (channel `channel` of `image` >
// 0.5, e.g. the meta-texture's edited channel), looked up at each sample's UV.
std::vector<float> region_from_texel_mask(const SurfaceSamples &samples, const Image &image, int channel);

}  // namespace texture
