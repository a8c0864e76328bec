// `texture project MESH (--view AZ,POLAR,R --image PNG)... -o ATLAS.png [--solver direct|adam]
// [--texture-size N] [--json]`: projects images taken from orbit cameras (renders, or photos
// aligned to those cameras) onto the mesh's atlas with the painting loop's trimap and
// project_back (paint/multiview_projection.h). A mesh without UVs is unwrapped first.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "atlas/unwrap.h"
#include "cli/mesh_flags.h"
#include "cli/registry.h"
#include "core/error.h"
#include "core/method_config.h"
#include "core/stopwatch.h"
#include "image/image_io.h"
#include "io/glb_export.h"
#include "io/mesh_io.h"
#include "paint/multiview_projection.h"
#include "paint/projection.h"
#include "paint/vertex_colors.h"
#include "render/camera.h"

namespace texture::cli {
namespace {

struct ProjectArgs {
  std::string mesh;
  std::vector<std::string> views;
  std::vector<std::string> images;
  std::string output;
  std::string solver;
  int texture_size = 0;  // 0 = atlas.texture_size of the config
  std::string up = "y";
  bool allow_external_files = false;
  std::string config;
  bool json = false;
  std::string colors = "atlas";
};

void run_project(const ProjectArgs& args) {
  MethodConfig cfg = args.config.empty() ? MethodConfig() : load_method_config(args.config);
  if (!args.solver.empty()) cfg.projection.solver = args.solver;
  if (args.texture_size != 0) cfg.atlas.texture_size = args.texture_size;
  cfg.projection.target = args.colors;
  require_solver_for_target(cfg.projection);
  const bool vertex = parse_color_target(args.colors) == ColorTarget::vertex;
  std::string out_ext = std::filesystem::path(args.output).extension().string();
  std::transform(out_ext.begin(), out_ext.end(), out_ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (vertex && out_ext != ".ply" && out_ext != ".glb")
    fail("-o " + args.output + ": --colors vertex writes the coloured mesh, .ply or .glb");
  // The reference's Adam solver is libtorch code: the torch-free front end hands this command
  // line to texture-nn (docs/ARCHITECTURE.md, "Two binaries").
  if (cfg.projection.solver == "adam" && !adam_projection_available()) run_in_network_binary();
  const int n = cfg.atlas.texture_size;
  if (n < 2 || (n & (n - 1)) != 0)
    fail("--texture-size " + std::to_string(n) + ": the atlas must be square with a power-of-two side");
  if (args.views.empty()) fail("project: give at least one --view AZ,POLAR,R with its --image PNG");
  if (args.views.size() != args.images.size())
    fail("project: " + std::to_string(args.views.size()) + " --view but " + std::to_string(args.images.size()) +
         " --image; give one image per view, in the same order");

  std::vector<ViewImage> views;
  for (std::size_t i = 0; i < args.views.size(); ++i) {
    ViewImage v;
    v.view = parse_view_spec(args.views[i]);
    v.image = load_image_rgb(args.images[i]);
    v.name = args.images[i];
    views.push_back(std::move(v));
  }

  const auto t0 = SteadyClock::now();
  MeshLoadOptions options;
  options.up = args.up;
  options.allow_external_files = args.allow_external_files;
  options.load_textures = false;
  Mesh mesh = load_mesh(args.mesh, options);
  bool unwrapped = false;
  if (!vertex && !mesh.has_uvs()) {
    UnwrapOptions u;
    u.resolution = n;
    u.gutter = cfg.atlas.gutter;
    unwrap(mesh, u);
    unwrapped = true;
  }
  const NormalizeTransform transform =
      normalize_mesh(mesh, cfg.geometry.normalize_scale, cfg.geometry.normalize_y_shift);
  const MultiviewProjection result = project_views(mesh, views, cfg);
  if (vertex) {
    invert_transform(mesh, transform);  // the file's own frame
    mesh.colors = vertex_colors_of(result.atlas, mesh.positions.size());
    mesh.materials.clear();
    mesh.face_material.clear();
    save_mesh(args.output, mesh, nullptr);
  } else {
    save_png(args.output, result.atlas);
  }
  const double seconds = seconds_since(t0);

  std::size_t painted = 0;
  for (auto p : result.painted) painted += p != 0;
  std::size_t filled = 0;  // coloured from the surface around them (paint/surface_fill.h)
  for (auto f : result.filled) filled += f != 0;
  if (args.json) {
    nlohmann::json j;
    j["atlas"] = args.output;
    j["solver"] = cfg.projection.solver;
    j["colors"] = args.colors;
    if (vertex) {
      j["mesh"] = args.output;
      j["painted_vertices"] = painted;
      j["filled_vertices"] = filled;
    } else {
      j["texture_size"] = n;
      j["unwrapped"] = unwrapped;
      j["painted_texels"] = painted;
      j["filled_texels"] = filled;
    }
    j["seconds"] = seconds;
    for (const auto& s : result.views)
      j["views"].push_back({{"azimuth", s.view.azimuth_deg},
                            {"polar", s.view.polar_deg},
                            {"radius", s.view.radius},
                            {"object_pixels", s.object_pixels},
                            {"weighted_pixels", s.weighted_pixels},
                            {"loss_rgb", s.loss_rgb},
                            {"loss_meta", s.loss_meta},
                            {"iterations", s.iterations},
                            {"projection_seconds", s.seconds}});
    std::printf("%s\n", j.dump().c_str());
    return;
  }
  for (const auto& s : result.views)
    std::printf("view %g,%g,%g: %zu object pixels, %zu in the loss, loss %.3e (rgb) + %.3e (z), %s %d it, %.3f s\n",
                s.view.azimuth_deg, s.view.polar_deg, s.view.radius, s.object_pixels, s.weighted_pixels, s.loss_rgb,
                s.loss_meta, cfg.projection.solver.c_str(), s.iterations, s.seconds);
  if (vertex)
    std::printf("wrote %s (%zu painted vertices, %zu filled from the surface around them, %.2f s)\n",
                args.output.c_str(), painted, filled, seconds);
  else
    std::printf("wrote %s (%dx%d, %zu painted texels, %zu filled from the surface around them%s, %.2f s)\n",
                args.output.c_str(), n, n, painted, filled, unwrapped ? ", mesh unwrapped" : "", seconds);
}

void setup_project(CLI::App& app) {
  auto args = std::make_shared<ProjectArgs>();
  auto* cmd = app.add_subcommand("project", "Project images from orbit-camera views onto the mesh's texture atlas");
  cmd->add_option("MESH", args->mesh, std::string("Mesh file (") + supported_mesh_extensions() + ")")->required();
  cmd->add_option("--view", args->views, "Camera of the next image: AZIMUTH,POLAR,RADIUS (repeat per image)")
      ->take_all();
  cmd->add_option("--image", args->images, "Image seen from the matching --view (square PNG/JPEG)")->take_all();
  cmd->add_option("-o,--output", args->output, "Output atlas PNG (--colors vertex: the coloured mesh, .ply or .glb)")
      ->required();
  cmd->add_option("--colors", args->colors,
                  "atlas: project into a texture atlas; vertex: onto the mesh's vertices (no UVs needed)")
      ->capture_default_str()
      ->check(CLI::IsMember({"atlas", "vertex"}));
  cmd->add_option("--solver", args->solver, "direct (default: normal equations + CG) | adam (the reference)")
      ->check(CLI::IsMember({"direct", "adam"}));
  cmd->add_option("--texture-size", args->texture_size, "Atlas side in texels, a power of two (default 1024)");
  add_allow_external_files(*cmd, args->allow_external_files);
  add_up_axis(*cmd, args->up);
  cmd->add_option("--config", args->config, "Method config JSON");
  cmd->add_flag("--json", args->json, "Print one JSON line instead of text");
  cmd->callback([args] { run_project(*args); });
}

}  // namespace

TEXTURE_COMMAND("project", setup_project);

}  // namespace texture::cli
