// `texture views MESH [--views auto] [--json]`: the views a painting would use
// and how much of the surface they cover (issue 18), without painting: the
// geometric half of `--views auto` alone (rasteriser + coverage, no diffusion,
// no libtorch call). The mesh is normalised as `texture paint` normalises it;
// UVs are not needed.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <optional>

#include "cli/mesh_flags.h"
#include "cli/registry.h"
#include "core/error.h"
#include "core/method_config.h"
#include "core/stopwatch.h"
#include "io/mesh_io.h"
#include "render/camera.h"
#include "render/coverage_report.h"
#include "render/rasterizer.h"
#include "render/view_planner.h"

namespace texture::cli {
namespace {

struct ViewsOptions {
  std::string mesh;
  std::string config_file;
  std::string views;
  std::string up = "y";
  std::optional<int> max_extra_views, render_size, candidates, samples;
  bool json = false;
};

MethodConfig views_config(const ViewsOptions &o) {
  MethodConfig c = o.config_file.empty() ? MethodConfig{} : load_method_config(o.config_file);
  if (o.views == "auto" || o.views == "fixed")
    c.coverage.views = o.views;
  else if (!o.views.empty())
    c.camera.views = parse_view_list(o.views);
  if (o.max_extra_views) c.coverage.max_extra_views = *o.max_extra_views;
  if (o.render_size) c.camera.render_size = *o.render_size;
  if (o.candidates) c.coverage.candidate_directions = *o.candidates;
  if (o.samples) c.coverage.samples = *o.samples;
  if (c.camera.render_size < 32 || c.camera.render_size > 8192) fail("--render-size must be in [32, 8192]");
  if (c.coverage.samples < 1 || c.coverage.samples > 50000000) fail("--samples must be in [1, 50000000]");
  return c;
}

void run(const ViewsOptions &o) {
  const MethodConfig config = views_config(o);
  Mesh mesh = load_mesh(o.mesh, MeshLoadOptions{o.up, false});
  normalize_mesh(mesh, config.geometry.normalize_scale, config.geometry.normalize_y_shift);

  const auto start = SteadyClock::now();
  ViewPlanner planner(mesh, config);
  const double sampling_s = seconds_since(start);
  // As in a painting: every view is rasterised at the render size (the
  // painter's frame), then measured; extra views are chosen once the schedule
  // is done.
  double raster_s = 0;
  auto paint = [&](const ViewSpec &view) {
    const auto t0 = SteadyClock::now();
    const RasterFrame frame = rasterize(mesh, orbit_camera(view, config.camera, config.camera.render_size));
    raster_s += seconds_since(t0);
    planner.record(view, frame);
  };
  for (const ViewSpec &view : config.camera.views) paint(view);
  while (const auto extra = planner.next_extra_view()) paint(*extra);
  const double total_s = seconds_since(start);

  if (o.json) {
    nlohmann::json j = coverage_json(planner);
    j["mesh"] = o.mesh;
    j["faces"] = mesh.faces.size();
    j["candidates"] = planner.candidate_count();
    j["seconds"] = {{"sampling", sampling_s},
                    {"raster_render_size", raster_s},
                    {"measure", planner.measure_seconds()},
                    {"selection", planner.selection_seconds()},
                    {"total", total_s}};
    std::printf("%s\n", j.dump(2).c_str());
    return;
  }
  std::printf("%-5s %8s %7s %6s %-9s %9s %9s %9s %s\n", "view", "azimuth", "polar", "radius", "direction", "new",
              "unseen", "grazing", "");
  for (const CoverageStep &s : planner.steps())
    std::printf("%-5d %8.1f %7.1f %6.2f %-9s %8.2f%% %8.2f%% %8.2f%% %s\n", s.index + 1, s.view.azimuth_deg,
                s.view.polar_deg, s.view.radius, s.direction.c_str(), 100 * s.new_area_fraction,
                100 * s.unseen_fraction, 100 * s.grazing_fraction, s.extra ? "extra" : "");
  std::printf("%s\n", coverage_summary(planner).c_str());
  if (planner.auto_views()) std::printf("auto views: %s\n", planner.stop_reason().c_str());
  const double views = static_cast<double>(planner.steps().size());
  std::printf(
      "time: %.3f s sampling (%zu samples), %.3f s measuring (%.1f "
      "ms/view), %.3f s selection "
      "(%zu candidates at %d px), %.3f s rasterising views at %d px "
      "(%.1f ms/view)\n",
      sampling_s, planner.samples().size(), planner.measure_seconds(), 1e3 * planner.measure_seconds() / views,
      planner.selection_seconds(), planner.candidate_count(), config.coverage.selection_render_size, raster_s,
      config.camera.render_size, 1e3 * raster_s / views);
}

void setup(CLI::App &app) {
  auto o = std::make_shared<ViewsOptions>();
  auto *cmd = app.add_subcommand("views",
                                 "The views a painting would use and the "
                                 "surface they cover (no painting)");
  cmd->add_option("mesh", o->mesh, "Mesh (OBJ, PLY, OFF, STL, glTF, GLB)")->required();
  cmd->add_option("--views", o->views, "auto | fixed | a view list 'AZ,POLAR,R;...' or a file (as for paint)");
  cmd->add_option("--max-extra-views", o->max_extra_views, "--views auto: at most this many extra views");
  cmd->add_option("--render-size", o->render_size, "Render size of the painted views (camera.render_size)");
  cmd->add_option("--candidates", o->candidates, "Candidate directions (coverage.candidate_directions)");
  cmd->add_option("--samples", o->samples, "Surface samples (coverage.samples)");
  cmd->add_option("--config", o->config_file, "Config file (JSON or YAML) with MethodConfig keys");
  add_up_axis(*cmd, o->up);
  cmd->add_flag("--json", o->json, "Print RUN/coverage.json's format instead of a table");
  cmd->callback([o] { run(*o); });
}

TEXTURE_COMMAND("views", setup);

}  // namespace
}  // namespace texture::cli
