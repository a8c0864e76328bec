// <texture/texture.h>: views, rendering and coverage (render), as `texture render` and
// `texture views` do them.
#include <texture/texture.h>

#include "api/convert.h"
#include "core/error.h"
#include "core/method_config.h"
#include "render/camera.h"
#include "render/rasterizer.h"
#include "render/texture_sampling.h"
#include "render/view_planner.h"

namespace texture::api {
namespace {

// The mesh as painting sees it: normalised by the method's scale and shift.
texture::Mesh normalised(const Mesh& mesh, const MethodConfig& config) {
  texture::Mesh m = mesh.impl().mesh;
  normalize_mesh(m, config.geometry.normalize_scale, config.geometry.normalize_y_shift);
  return m;
}

texture::Image colour_texture(const Mesh& mesh, const RenderSettings& settings, const MethodConfig& config) {
  if (settings.texture) {
    texture::Image t = to_internal(*settings.texture);
    if (t.channels < 3) fail("render: the texture needs 3 channels, it has " + std::to_string(t.channels));
    return t;
  }
  for (const auto& material : mesh.impl().mesh.materials)
    if (material.diffuse_texture.channels >= 3) return material.diffuse_texture;
  const auto& c = config.trimap.default_color;  // the unpainted colour, as `texture render`
  texture::Image t(1, 1, 3);
  t.data = {c[0], c[1], c[2]};
  return t;
}

}  // namespace

std::vector<View> default_views() {
  std::vector<View> out;
  for (const ViewSpec& v : MethodConfig().camera.views) out.push_back(to_public(v));
  return out;
}

std::vector<View> parse_views(const std::string& text) {
  std::vector<View> out;
  for (const ViewSpec& v : parse_view_list(text)) out.push_back(to_public(v));
  return out;
}

Image render(const Mesh& mesh, const View& view, const RenderSettings& settings) {
  if (settings.size < 8 || settings.size > 8192)
    fail("render: size " + std::to_string(settings.size) + " is not in [8, 8192]");
  const MethodConfig config;
  if (settings.output == RenderOutput::color && !mesh.has_uvs())
    fail("render: the mesh has no UVs (unwrap it first) for a colour render");
  const texture::Mesh m = normalised(mesh, config);
  const RasterFrame frame = rasterize(m, orbit_camera(to_internal(view), config.camera, settings.size));
  if (settings.output == RenderOutput::color)
    return to_public(render_color(frame, colour_texture(mesh, settings, config), settings.background));
  return to_public(frame_channel_image(frame, settings.output == RenderOutput::depth    ? FrameChannel::depth
                                              : settings.output == RenderOutput::normal ? FrameChannel::normal
                                                                                        : FrameChannel::mask));
}

Coverage coverage(const Mesh& mesh, const std::vector<View>& views, bool auto_views) {
  MethodConfig config;
  config.coverage.views = auto_views ? "auto" : "fixed";
  config.camera.views.clear();
  for (const View& v : views) config.camera.views.push_back(to_internal(v));
  if (config.camera.views.empty()) fail("coverage: no views");
  const texture::Mesh m = normalised(mesh, config);
  ViewPlanner planner(m, config);
  Coverage out;
  auto record = [&](const ViewSpec& view) {
    planner.record(view);  // rasterised at camera.render_size, as a painting's views
    out.views.push_back(to_public(view));
  };
  for (const ViewSpec& view : config.camera.views) record(view);
  while (const auto extra = planner.next_extra_view()) record(*extra);
  out.unseen_fraction = planner.unseen_fraction();
  out.grazing_fraction = planner.grazing_fraction();
  out.enclosed_fraction = planner.enclosed_fraction();
  return out;
}

}  // namespace texture::api
