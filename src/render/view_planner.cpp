#include "render/view_planner.h"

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

std::vector<ViewSpec> candidate_views(const std::vector<ViewSpec> &schedule, int count) {
  std::vector<float> radii;
  for (const auto &v : schedule)
    if (std::find(radii.begin(), radii.end(), v.radius) == radii.end()) radii.push_back(v.radius);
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
    : mesh_(mesh), config_(config), samples_(sample_surface(mesh, config.coverage.samples)), whole_(samples_) {
  const CoverageConfig &c = config_.coverage;
  if (c.views != "fixed" && c.views != "auto") fail("coverage.views '" + c.views + "': expected fixed or auto");
  if (c.max_extra_views < 0 || c.max_extra_views > 100) fail("coverage.max_extra_views must be in [0, 100]");
  if (c.candidate_directions < 1 || c.candidate_directions > 4096)
    fail("coverage.candidate_directions must be in [1, 4096]");
  if (c.selection_render_size < 16 || c.selection_render_size > 8192)
    fail("coverage.selection_render_size must be in [16, 8192]");
}

void ViewPlanner::set_region(std::vector<float> region) {
  if (!steps_.empty()) fail("coverage: the region must be set before the first view");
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

void ViewPlanner::build_candidates() {
  candidates_built_ = true;
  const int size = config_.coverage.selection_render_size;
  const std::vector<ViewSpec> views = candidate_views(config_.camera.views, config_.coverage.candidate_directions);
  candidates_.resize(views.size());
  // One candidate per task, each rasterised on one thread: at this size a frame
  // is small and the threads of one rasterisation would mostly wait for each
  // other.
  RasterOptions one_thread;
  one_thread.threads = 1;
  render_detail::parallel_for(static_cast<int>(views.size()), 0, [&](int i) {
    const Camera camera = orbit_camera(views[i], config_.camera, size);
    const RasterFrame frame = rasterize(mesh_, camera, one_thread);
    candidates_[i] = Candidate{
        views[i], visible_samples(samples_, camera, frame, config_.coverage.grazing_cos, config_.coverage.face_on_cos)};
  });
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
                   ": hidden from every outside view, e.g. closed cavities)";
    return std::nullopt;
  }
  candidates_[best].used = true;
  ++extra_views_;
  return candidates_[best].view;
}

}  // namespace texture
