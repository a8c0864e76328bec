// `texture render MESH --view AZ,POLAR,R --what color|depth|normal|mask -o OUT.png`: one view of
// a mesh as the painting loop sees it (METHOD.md section 3: the mesh is normalised first and
// the orbit camera looks at (0, 0.25, 0)).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <array>
#include <cstdio>
#include <memory>
#include <string>

#include "cli/mesh_flags.h"
#include "cli/registry.h"
#include "core/error.h"
#include "core/method_config.h"
#include "geometry/mesh.h"
#include "image/image_io.h"
#include "io/mesh_io.h"
#include "render/camera.h"
#include "render/rasterizer.h"
#include "render/texture_sampling.h"
#include "paint/vertex_colors.h"

namespace texture::cli {
namespace {

struct RenderArgs {
  std::string mesh;
  std::string texture;
  std::string view;
  int size = 0;  // 0 = camera.render_size of the config
  std::string what = "color";
  std::string up = "y";
  bool allow_external_files = false;
  std::string background = "1,1,1";
  std::string config;
  std::string output;
};

std::array<float, 3> parse_colour(const std::string& text) {
  std::array<float, 3> c{};
  char tail = 0;
  if (std::sscanf(text.c_str(), "%f,%f,%f%c", &c[0], &c[1], &c[2], &tail) != 3)
    fail("--background " + text + ": expected R,G,B in [0, 1]");
  for (float v : c)
    if (!(v >= 0.f && v <= 1.f)) fail("--background " + text + ": expected R,G,B in [0, 1]");
  return c;
}

// The texture to sample: --texture (an atlas: square, power of two), else the mesh's own
// single diffuse texture, else the unpainted sentinel colour. (A mesh with vertex colours and no
// texture renders those instead.)
Image colour_texture(const RenderArgs& args, const Mesh& mesh, const MethodConfig& config) {
  if (!args.texture.empty()) {
    Image t = load_image_rgb(args.texture);
    require_square_power_of_two(t, args.texture);
    return t;
  }
  const Image* own = nullptr;
  int textured = 0;
  for (const auto& m : mesh.materials)
    if (!m.diffuse_texture.empty()) own = &m.diffuse_texture, ++textured;
  if (textured > 1) fail(args.mesh + ": the mesh has several textures; pass the atlas with --texture");
  if (own && own->channels >= 3) return *own;
  const auto& c = config.trimap.default_color;
  Image t(1, 1, 3);
  t.data = {c[0], c[1], c[2]};
  return t;
}

void run_render(const RenderArgs& args) {
  const MethodConfig config = args.config.empty() ? MethodConfig() : load_method_config(args.config);
  const ViewSpec view = parse_view_spec(args.view);
  const int size = args.size > 0 ? args.size : config.camera.render_size;
  if (size > 16384) fail("--size " + std::to_string(size) + ": at most 16384");
  const std::array<float, 3> background = parse_colour(args.background);

  MeshLoadOptions options;
  options.up = args.up;
  options.allow_external_files = args.allow_external_files;
  options.load_textures = args.what == "color" && args.texture.empty();
  Mesh mesh = load_mesh(args.mesh, options);
  // A mesh with vertex colours and no texture (`paint --colors vertex`'s mesh.ply) shows them.
  const bool vertex_colors = args.what == "color" && args.texture.empty() && mesh.has_colors() && !mesh.has_texture();
  if (args.what == "color" && !vertex_colors && !mesh.has_uvs())
    fail(args.mesh + ": the mesh has no UVs or vertex colours, so it has no colour to render (unwrap it first)");
  normalize_mesh(mesh, config.geometry.normalize_scale, config.geometry.normalize_y_shift);

  const RasterFrame frame = rasterize(mesh, orbit_camera(view, config.camera, size));
  require_object_in_frame(frame, args.mesh + ": view " + args.view);

  Image out;
  if (vertex_colors) {
    const Image colors = vertex_color_image(mesh);
    Image back(size, size, 3);
    for (std::size_t i = 0; i < back.data.size(); ++i) back.data[i] = background[i % 3];
    out = render_vertex_colors(frame, mesh, colors, &back, true);
  } else if (args.what == "color") {
    out = render_color(frame, colour_texture(args, mesh, config), background.data());
  } else {
    out = frame_channel_image(frame, args.what == "depth"    ? FrameChannel::depth
                                     : args.what == "normal" ? FrameChannel::normal
                                                             : FrameChannel::mask);
  }
  save_png(args.output, out);
  std::printf("wrote %s (%dx%d, %zu object pixels, %s view)\n", args.output.c_str(), out.width, out.height,
              object_pixel_count(frame), direction_word(view, config.camera).c_str());
}

void setup_render(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  auto* cmd = app.add_subcommand("render", "Render one view of a mesh: colour, depth, z-normal or mask");
  cmd->add_option("MESH", args->mesh, std::string("Mesh file (") + supported_mesh_extensions() + ")")->required();
  cmd->add_option("--view", args->view, "Camera: AZIMUTH,POLAR,RADIUS (degrees, degrees, units), e.g. 0,60,1.5")
      ->required();
  cmd->add_option("--what", args->what,
                  "color (texture), depth (the reference's normalised depth), normal (clamped face-normal z), "
                  "mask")
      ->check(CLI::IsMember({"color", "depth", "normal", "mask"}));
  cmd->add_option("--texture", args->texture,
                  "Atlas PNG/JPEG to sample (square, power of two); default: the "
                  "mesh's own texture, else the unpainted colour");
  cmd->add_option("--size", args->size, "Image side in pixels (default: camera.render_size, 1200)")
      ->check(CLI::Range(1, 16384));
  add_allow_external_files(*cmd, args->allow_external_files);
  add_up_axis(*cmd, args->up);
  cmd->add_option("--background", args->background, "Background colour R,G,B in [0, 1] for --what color");
  cmd->add_option("--config", args->config, "Method config JSON (camera, geometry, default colour)");
  cmd->add_option("-o,--output", args->output, "Output PNG")->required();
  cmd->callback([args] { run_render(*args); });
}

}  // namespace

TEXTURE_COMMAND("render", setup_render);

}  // namespace texture::cli
