#include "render/enclosure.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/stopwatch.h"
#include "render/camera.h"
#include "render/parallel.h"
#include "render/rasterizer.h"

namespace texture {

OutsideVisibility outside_visibility(const Mesh& mesh, const SurfaceSamples& samples, const CoverageConfig& config) {
  const auto start = SteadyClock::now();
  OutsideVisibility out;
  out.visible.assign(samples.size(), 1.f);
  if (config.enclosure_directions <= 0) return out;
  if (config.enclosure_directions > 4096) fail("coverage.enclosure_directions must be in [0, 4096]");
  if (config.enclosure_distances.empty()) fail("coverage.enclosure_distances must not be empty");
  for (float d : config.enclosure_distances)
    if (!(d > 1.f && d <= 100.f)) fail("coverage.enclosure_distances must be in (1, 100]");
  if (config.enclosure_render_size < 16 || config.enclosure_render_size > 4096)
    fail("coverage.enclosure_render_size must be in [16, 4096]");
  if (mesh.positions.empty()) fail("coverage: the mesh has no vertices");
  out.directions = config.enclosure_directions;
  out.distances = config.enclosure_distances;
  out.render_size = config.enclosure_render_size;

  Eigen::Vector3f lo = mesh.positions[0], hi = mesh.positions[0];
  for (const auto& p : mesh.positions) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const Eigen::Vector3f centre = 0.5f * (lo + hi);
  float radius = 0.f;
  for (const auto& p : mesh.positions) radius = std::max(radius, (p - centre).norm());
  radius = std::max(radius, 1e-6f);

  const double pi = 3.14159265358979323846, golden_angle = pi * (3.0 - std::sqrt(5.0));
  const int eyes = out.cameras();
  std::vector<SampleVisibility> seen(eyes);
  RasterOptions one_thread;
  one_thread.threads = 1;
  render_detail::parallel_for(eyes, 0, [&](int k) {
    const int i = k % out.directions;
    const float distance = out.distances[k / out.directions];
    const double y = 1.0 - 2.0 * (i + 0.5) / out.directions, ring = std::sqrt(std::max(0.0, 1.0 - y * y));
    const Eigen::Vector3f direction(static_cast<float>(ring * std::sin(i * golden_angle)), static_cast<float>(y),
                                    static_cast<float>(ring * std::cos(i * golden_angle)));
    Camera camera;
    camera.eye = centre + distance * radius * direction;
    camera.target = centre;
    camera.up = Eigen::Vector3f(0.f, 1.f, 0.f);
    // The bounding sphere subtends asin(1 / distance) around the axis; a little margin keeps
    // its silhouette off the image border.
    camera.fov_deg = static_cast<float>(2.0 * std::asin(1.0 / distance) * 180.0 / pi * 1.02);
    camera.width = camera.height = out.render_size;
    const RasterFrame frame = rasterize(mesh, camera, one_thread);
    seen[k] = visible_samples(samples, camera, frame, config.grazing_cos, 1.f);
  });
  double enclosed = 0;
  for (std::size_t s = 0; s < samples.size(); ++s) {
    bool any = false;
    for (int k = 0; k < eyes && !any; ++k) any = seen[k].test(seen[k].well, s);
    out.visible[s] = any ? 1.f : 0.f;
    if (!any) enclosed += samples.weight[s];
  }
  out.enclosed_fraction = enclosed;
  out.seconds = seconds_since(start);
  return out;
}

}  // namespace texture
