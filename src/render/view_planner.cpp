#include "render/view_planner.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "core/stopwatch.h"
#include "render/camera.h"
#include "render/parallel.h"
#include "render/rasterizer.h"

namespace texture {
namespace {

float round_tenth(double degrees) { return static_cast<float>(std::round(degrees * 10.0) / 10.0); }

std::string percent(double fraction) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f%%", 100.0 * fraction);
  return text;
}

}  // namespace

std::vector<ViewSpec> candidate_views(const std::vector<ViewSpec> &schedule, int count,
                                      const std::vector<float> &distances) {
  std::vector<float> radii;
  for (float scale : distances)
    for (const auto &v : schedule)
      if (std::find(radii.begin(), radii.end(), v.radius * scale) == radii.end()) radii.push_back(v.radius * scale);
  const double pi = 3.14159265358979323846;
  const double golden_angle = 180.0 * (3.0 - std::sqrt(5.0));  // degrees
  std::vector<ViewSpec> out;
  for (float r : radii)
    for (int i = 0; i < count; ++i) {
      const double y = 1.0 - 2.0 * (i + 0.5) / count;  // cos(polar), never exactly +-1
      const double polar = std::acos(y) * 180.0 / pi;
      const double azimuth = std::fmod(i * golden_angle, 360.0);
      out.push_back(ViewSpec{round_tenth(azimuth), round_tenth(polar), r});
    }
  return out;
}

std::vector<float> region_from_texel_mask(const SurfaceSamples &samples, const Image &image, int channel) {
  if (image.empty() || channel >= image.channels) fail("coverage: no such mask channel");
  std::vector<float> region(samples.size(), 0.f);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    // OBJ UVs (v up) on an image with row 0 at the top, as
    // render/texture_sampling does.
    const float u = std::clamp(samples.uv[i].x(), 0.f, 1.f), v = std::clamp(samples.uv[i].y(), 0.f, 1.f);
    const int x = std::min(static_cast<int>(u * image.width), image.width - 1);
    const int y = std::min(static_cast<int>((1.f - v) * image.height), image.height - 1);
    region[i] = image.data[(static_cast<std::size_t>(y) * image.width + x) * image.channels + channel] > 0.5f;
  }
  return region;
}

ViewPlanner::ViewPlanner(const Mesh &mesh, const MethodConfig &config)
    : mesh_(mesh),
      config_(config),
      samples_(sample_surface(mesh, config.coverage.samples)),
      outside_(outside_visibility(mesh, samples_, config.coverage)),
      whole_(samples_, outside_.visible) {
  const CoverageConfig &c = config_.coverage;
  if (c.views != "fixed" && c.views != "auto") fail("coverage.views '" + c.views + "': expected fixed or auto");
  if (c.max_extra_views < 0 || c.max_extra_views > 100) fail("coverage.max_extra_views must be in [0, 100]");
  if (c.candidate_directions < 1 || c.candidate_directions > 4096)
    fail("coverage.candidate_directions must be in [1, 4096]");
  if (c.selection_render_size < 16 || c.selection_render_size > 8192)
    fail("coverage.selection_render_size must be in [16, 8192]");
  if (c.refine_rings < 0 || c.refine_rings > 8) fail("coverage.refine_rings must be in [0, 8]");
  if (c.candidate_distances.empty()) fail("coverage.candidate_distances must not be empty");
  for (float d : c.candidate_distances)
    if (!(d >= 0.5f && d <= 10.f)) fail("coverage.candidate_distances must be in [0.5, 10]");
}

void ViewPlanner::set_region(std::vector<float> region) {
  if (!steps_.empty()) fail("coverage: the region must be set before the first view");
  // The edited area no outside camera sees is left to the fill, as everywhere else.
  if (region.size() == outside_.visible.size())
    for (std::size_t i = 0; i < region.size(); ++i) region[i] *= outside_.visible[i];
  region_.emplace(samples_, std::move(region));
}

void ViewPlanner::record(const ViewSpec &view, const RasterFrame &frame) {
  const auto t0 = SteadyClock::now();
  const Camera camera = orbit_camera(view, config_.camera, frame.width);
  const SampleVisibility seen =
      visible_samples(samples_, camera, frame, config_.coverage.grazing_cos, config_.coverage.face_on_cos);
  CoverageStep step;
  step.index = static_cast<int>(steps_.size());
  step.view = view;
  step.direction = direction_word(view, config_.camera);
  step.extra = step.index >= static_cast<int>(config_.camera.views.size());
  step.new_area_fraction = whole_.add(seen);
  step.unseen_fraction = whole_.unseen_fraction();
  step.grazing_fraction = whole_.grazing_fraction();
  if (region_) region_->add(seen);
  step.region_unseen_fraction = target_coverage().unseen_fraction();
  step.region_grazing_fraction = target_coverage().grazing_fraction();
  steps_.push_back(step);
  measure_s_ += seconds_since(t0);
}

void ViewPlanner::record(const ViewSpec &view) {
  const int size = config_.camera.render_size;
  const RasterFrame frame = rasterize(mesh_, orbit_camera(view, config_.camera, size));
  record(view, frame);
}

SampleVisibility ViewPlanner::selection_visibility(const ViewSpec &view) const {
  // One view per task, each rasterised on one thread: at this size a frame is
  // small and the threads of one rasterisation would mostly wait for each
  // other. Farther views render larger, so the object spans as many pixels in
  // each (views at the nearest schedule radius render at
  // selection_render_size).
  const int size = static_cast<int>(
      std::min(8192L, std::lround(config_.coverage.selection_render_size * view.radius / nearest_radius_)));
  const Camera camera = orbit_camera(view, config_.camera, size);
  RasterOptions one_thread;
  one_thread.threads = 1;
  const RasterFrame frame = rasterize(mesh_, camera, one_thread);
  return visible_samples(samples_, camera, frame, config_.coverage.grazing_cos, config_.coverage.face_on_cos);
}

void ViewPlanner::build_candidates() {
  candidates_built_ = true;
  const std::vector<ViewSpec> views = candidate_views(config_.camera.views, config_.coverage.candidate_directions,
                                                      config_.coverage.candidate_distances);
  nearest_radius_ = views.empty() ? 1.f : views[0].radius;
  for (const ViewSpec &v : views) nearest_radius_ = std::min(nearest_radius_, v.radius);
  candidates_.resize(views.size());
  render_detail::parallel_for(static_cast<int>(views.size()), 0, [&](int i) {
    candidates_[i] = Candidate{views[i], selection_visibility(views[i])};
  });
}

ViewSpec ViewPlanner::refine(const ViewSpec &start, double start_unseen_gain) {
  // Compass search on the sphere (pattern search, Hooke & Jeeves 1961): rings
  // of directions around the best view so far, at half the candidates' mean
  // spacing, then a quarter, ...; the best of a ring replaces the centre when
  // it sees more of the still-unseen area. Finds the one direction that looks
  // into a narrow opening the candidate set straddles. Only unseen area
  // counts here: grazing area is seen from a broad cone of directions, which
  // the candidates sample well enough, and chasing the 128 px score of
  // grazing area would trade away unseen area the candidate already saw.
  const CoverageConfig &c = config_.coverage;
  const double pi = 3.14159265358979323846, deg = pi / 180.0;
  double step = std::sqrt(4.0 * pi / c.candidate_directions) / 2.0;  // radians
  ViewSpec best = start;
  double best_gain = start_unseen_gain;
  constexpr int ring = 6;
  for (int r = 0; r < c.refine_rings; ++r, step /= 2.0) {
    const double a = best.azimuth_deg * deg, p = best.polar_deg * deg;
    const Eigen::Vector3d d(std::sin(p) * std::sin(a), std::cos(p), std::sin(p) * std::cos(a));
    const Eigen::Vector3d helper = std::fabs(d.y()) < 0.9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitX();
    const Eigen::Vector3d e1 = d.cross(helper).normalized(), e2 = d.cross(e1);
    std::vector<ViewSpec> probes(ring);
    for (int k = 0; k < ring; ++k) {
      const double t = 2.0 * pi * k / ring;
      const Eigen::Vector3d q =
          (std::cos(step) * d + std::sin(step) * (std::cos(t) * e1 + std::sin(t) * e2)).normalized();
      double az = std::atan2(q.x(), q.z()) / deg;
      if (az < 0) az += 360.0;
      probes[k] = ViewSpec{round_tenth(az), round_tenth(std::acos(std::clamp(q.y(), -1.0, 1.0)) / deg), best.radius};
    }
    std::vector<double> gains(ring);
    render_detail::parallel_for(
        ring, 0, [&](int k) { gains[k] = target_coverage().gain(selection_visibility(probes[k]), 0.0); });
    const int k = static_cast<int>(std::max_element(gains.begin(), gains.end()) - gains.begin());  // ties: the first
    if (gains[k] > best_gain * (1.0 + c.refine_min_improvement)) best_gain = gains[k], best = probes[k];
  }
  return best;
}

std::optional<ViewSpec> ViewPlanner::next_extra_view() {
  const CoverageConfig &c = config_.coverage;
  if (!auto_views()) {
    stop_reason_ = "fixed views (coverage.views = fixed)";
    return std::nullopt;
  }
  if (steps_.size() < config_.camera.views.size()) fail("coverage: extra views come after the fixed schedule");
  const SurfaceCoverage &target = target_coverage();
  const std::string where = region_ ? " of the edited area" : "";
  if (target.unseen_fraction() <= c.unseen_target && target.grazing_fraction() <= c.grazing_target) {
    stop_reason_ = "targets met: unseen " + percent(target.unseen_fraction()) + " <= " + percent(c.unseen_target) +
                   ", grazing " + percent(target.grazing_fraction()) + " <= " + percent(c.grazing_target) + where;
    return std::nullopt;
  }
  if (extra_views_ >= c.max_extra_views) {
    stop_reason_ = "max_extra_views (" + std::to_string(c.max_extra_views) + ") reached: unseen " +
                   percent(target.unseen_fraction()) + ", grazing " + percent(target.grazing_fraction()) + where;
    return std::nullopt;
  }
  const auto t0 = SteadyClock::now();
  if (!candidates_built_) build_candidates();
  int best = -1;
  double best_gain = 0;
  for (std::size_t i = 0; i < candidates_.size(); ++i) {
    if (candidates_[i].used) continue;
    const double g = target.gain(candidates_[i].visibility, c.grazing_weight, c.face_on_weight);
    if (g > best_gain) best_gain = g, best = static_cast<int>(i);  // ties: the first candidate
  }
  selection_s_ += seconds_since(t0);
  if (best < 0 || best_gain < c.min_view_gain) {
    stop_reason_ = "no candidate view gains " + percent(c.min_view_gain) + " (left unseen " +
                   percent(target.unseen_fraction()) + ", grazing " + percent(target.grazing_fraction()) + where +
                   ": seen only from eyes the candidates do not reach)";
    return std::nullopt;
  }
  candidates_[best].used = true;
  ++extra_views_;
  const auto t1 = SteadyClock::now();
  const ViewSpec chosen = refine(candidates_[best].view, target.gain(candidates_[best].visibility, 0.0));
  selection_s_ += seconds_since(t1);
  return chosen;
}

}  // namespace texture
