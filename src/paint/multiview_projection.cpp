#include "paint/multiview_projection.h"

#include <algorithm>
#include <string>

#include "core/error.h"
#include "paint/projection.h"
#include "paint/texel_taps.h"
#include "paint/trimap.h"
#include "paint/vertex_colors.h"
#include "render/camera.h"
#include "render/rasterizer.h"
#include "paint/surface_fill.h"

namespace texture {

MultiviewProjection project_views(const Mesh& mesh, const std::vector<ViewImage>& views, const MethodConfig& cfg) {
  if (views.empty()) fail("project: no view given");
  const bool vertex = parse_color_target(cfg.projection.target) == ColorTarget::vertex;
  if (!vertex && !mesh.has_uvs()) fail("project: the mesh has no UVs");
  const int n = cfg.atlas.texture_size;
  if (n < 2 || (n & (n - 1)) != 0 || n > 16384)
    fail("project: the texture size must be a power of two in [2, 16384], got " + std::to_string(n));
  const int size = views.front().image.width;
  for (const auto& v : views) {
    const std::string what = v.name.empty() ? "project: an image" : v.name;
    if (v.image.channels != 3) fail(what + ": expected an RGB image");
    if (v.image.width != v.image.height) fail(what + ": the image must be square (it is one orbit-camera view)");
    if (v.image.width != size)
      fail(what + ": the image is " + std::to_string(v.image.width) + "x" + std::to_string(v.image.height) +
           ", the other views are " + std::to_string(size) + "x" + std::to_string(size));
  }
  MultiviewProjection out;
  const auto& dc = cfg.trimap.default_color;
  if (vertex) {  // one texel per vertex (paint/vertex_colors.h)
    out.atlas = vertex_color_image(mesh.positions.size(), 3, dc);
    out.meta = vertex_color_image(mesh.positions.size(), 3, {0.f, 0.f, 0.f});
  } else {
    out.atlas = Image(n, n, 3);
    for (std::size_t i = 0; i < static_cast<std::size_t>(n) * n; ++i)
      for (int c = 0; c < 3; ++c) out.atlas.data[3 * i + c] = dc[c];  // unpainted: the sentinel
    out.meta = Image(n, n, 3, 0.f);
  }
  out.painted.assign(static_cast<std::size_t>(out.atlas.width) * out.atlas.height, 0);
  const auto render = [&](const RasterFrame& frame, const Image& colors, const Image* background, bool clamp,
                          bool painted_only) {
    if (!vertex) return render_from_frame(frame, colors, background, clamp);
    return render_vertex_colors(frame, mesh, colors, background, clamp, painted_only ? &out.painted : nullptr, dc);
  };

  for (const auto& v : views) {
    const std::string what = v.name.empty() ? "project: view" : v.name;
    const RasterFrame frame = rasterize(mesh, orbit_camera(v.view, cfg.camera, size));
    require_object_in_frame(frame, what);
    // The same renders the painting loop takes: the atlas as is over the image (whose
    // background is the photo's), the meta texture, and the z-normals.
    const Image rgb_raw = render(frame, out.atlas, &v.image, true, true);
    Image z_cache = render(frame, out.meta, nullptr, false, false);
    for (float& z : z_cache.data) z = std::min(std::max(z, 0.f), 1.f);
    const TrimapInputs ti = trimap_inputs_from_render(frame, rgb_raw, z_cache);
    const Trimap trimap = calculate_trimap(ti, TrimapMode::generation, cfg.trimap);

    ProjectBackInputs pb;
    pb.frame = &frame;
    pb.background = v.image;
    pb.target = v.image;
    pb.update_mask = trimap.update;
    pb.z_normals = ti.z_normals;
    pb.vertex_mesh = vertex ? &mesh : nullptr;
    ProjectionMask mask;
    const ProjectionResult r = project_back(pb, z_cache, out.atlas, out.meta, cfg.projection, &mask);

    ViewProjectionStats s;
    s.view = v.view;
    s.object_pixels = object_pixel_count(frame);
    for (std::size_t i = 0; i < frame.pixels(); ++i) {
      if (!(mask.weights.data[i] > 0.f) || !frame.mask[i]) continue;
      ++s.weighted_pixels;
      if (vertex) {
        for (int k = 0; k < 3; ++k) out.painted[static_cast<std::size_t>(mesh.faces[frame.face_id[i]][k])] = 1;
        continue;
      }
      const TexelTaps t = texel_taps(frame.uv[2 * i], frame.uv[2 * i + 1], n, n);
      for (int k = 0; k < 4; ++k)
        if (t.index[k] >= 0 && t.weight[k] > 0.f) out.painted[t.index[k]] = 1;
    }
    s.loss_rgb = r.loss.rgb;
    s.loss_meta = r.loss.meta;
    s.iterations = r.iterations;
    s.seconds = r.seconds;
    out.views.push_back(s);
  }
  if (vertex)
    out.filled = fill_vertices_from_surface(mesh, out.atlas, out.painted);
  else
    finish_atlas(mesh, out.atlas, out.painted, cfg.atlas.gutter, &out.filled);
  return out;
}

}  // namespace texture
