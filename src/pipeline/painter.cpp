#include "pipeline/painter.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "image/ops.h"
#include "paint/checkerboard.h"
#include "paint/crop.h"
#include "paint/edit_tally.h"
#include "paint/texel_taps.h"
#include "render/camera.h"
#include "render/rasterizer.h"
#include "paint/surface_fill.h"

namespace texture {
namespace {

bool is_sentinel(const float* rgb, const std::array<float, 3>& sentinel, float threshold) {
  const float l1 = std::fabs(rgb[0] - sentinel[0]) + std::fabs(rgb[1] - sentinel[1]) + std::fabs(rgb[2] - sentinel[2]);
  return l1 < threshold;
}

// The reference's use_median render (which is a mean): unpainted texels take the mean colour
// of the painted ones, so no sentinel colour leaks into the diffusion input.
Image with_unpainted_as_mean(const Image& texture, const TrimapConfig& cfg) {
  double sum[3] = {0, 0, 0};
  size_t n = 0;
  const size_t texels = static_cast<size_t>(texture.width) * texture.height;
  for (size_t i = 0; i < texels; ++i) {
    const float* p = &texture.data[i * 3];
    if (is_sentinel(p, cfg.default_color, cfg.sentinel_l1)) continue;
    for (int c = 0; c < 3; ++c) sum[c] += p[c];
    ++n;
  }
  if (n == 0) return texture;  // nothing painted yet: the reference would produce NaN here
  Image out = texture;
  for (size_t i = 0; i < texels; ++i)
    if (is_sentinel(&texture.data[i * 3], cfg.default_color, cfg.sentinel_l1))
      for (int c = 0; c < 3; ++c) out.data[i * 3 + c] = static_cast<float>(sum[c] / n);
  return out;
}

}  // namespace

PaintMode parse_paint_mode(const std::string& name) {
  PaintMode m;
  if (name == "full") return m;
  if (name == "inpaint") {
    m.checkerboard = false;
    return m;
  }
  if (name == "keep") {
    m.checkerboard = false;
    m.inpainting = false;
    return m;
  }
  if (name == "naive") {
    m = PaintMode{false, false, false, true};
    return m;
  }
  fail("unknown paint mode '" + name + "' (naive | keep | inpaint | full)");
}

std::vector<std::uint8_t> painted_texels(const Image& texture, const TrimapConfig& config) {
  const size_t texels = static_cast<size_t>(texture.width) * texture.height;
  std::vector<std::uint8_t> painted(texels);
  for (size_t i = 0; i < texels; ++i)
    painted[i] = !is_sentinel(&texture.data[i * 3], config.default_color, config.sentinel_l1);
  return painted;
}

Painter::Painter(const Mesh& mesh, const MethodConfig& config, PaintMode mode, ViewGenerator& generator,
                 PainterOptions options)
    : mesh_(mesh),
      config_(config),
      mode_(mode),
      generator_(generator),
      options_(std::move(options)),
      colors_(parse_color_target(config.projection.target)),
      trimap_(config.trimap) {
  // METHOD.md s6: in editing everything that is not refine is keep. The reference's sentinel
  // test would also "generate" (and fill) any texel of the user's texture within L1 0.1 of the
  // sentinel magenta; a texel never matches L1 < 0.
  if (options_.trimap_mode != TrimapMode::generation) trimap_.sentinel_l1 = 0.f;
  if (colors_ == ColorTarget::atlas && !mesh_.has_uvs()) fail("painting needs a mesh with UVs (unwrap it first)");
  if (colors_ == ColorTarget::vertex && options_.trimap_mode == TrimapMode::scribble_edit)
    fail("scribble editing paints an atlas: vertex colours are not supported");
  if (config_.camera.views.empty()) fail("the view list is empty");
}

Image Painter::background_for(int size) const {
  if (!options_.background_image.empty()) {
    if (options_.background_image.width == size && options_.background_image.height == size)
      return options_.background_image;
    return resize_bilinear(options_.background_image, size, size);
  }
  Image bg(size, size, 3);
  for (size_t i = 0; i < bg.data.size(); ++i) bg.data[i] = options_.background_color[i % 3];
  return bg;
}

Image Painter::render_state(const RasterFrame& frame, const Image& colors, const Image* background, bool clamp,
                            bool painted_only) const {
  if (colors_ == ColorTarget::atlas) return render_from_frame(frame, colors, background, clamp);
  if (!painted_only) return render_vertex_colors(frame, mesh_, colors, background, clamp);
  const std::vector<std::uint8_t> painted = painted_texels(colors, trimap_);
  return render_vertex_colors(frame, mesh_, colors, background, clamp, &painted, config_.trimap.default_color);
}

PaintState Painter::initial_state(const Image* initial_texture, const Image* reference_texture) const {
  const int n = config_.atlas.texture_size;
  PaintState s;
  if (colors_ == ColorTarget::vertex) {
    s.texture = vertex_color_image(mesh_.positions.size(), 3, config_.trimap.default_color);
    s.meta = vertex_color_image(mesh_.positions.size(), 3, {0.f, 0.f, 0.f});
  } else {
    s.texture = Image(n, n, 3);
    for (size_t i = 0; i < s.texture.data.size(); ++i) s.texture.data[i] = config_.trimap.default_color[i % 3];
    s.meta = Image(n, n, 3, 0.f);
  }
  if (initial_texture) {
    if (initial_texture->width != s.texture.width || initial_texture->height != s.texture.height ||
        initial_texture->channels != 3)
      fail(colors_ == ColorTarget::vertex
               ? "the initial vertex colours must have one RGB colour per vertex"
               : "the initial texture must be " + std::to_string(n) + "x" + std::to_string(n) + " RGB");
    s.texture = *initial_texture;
  }
  if (reference_texture) {
    if (!initial_texture) fail("a reference texture needs the initial texture");
    if (reference_texture->width != n || reference_texture->height != n || reference_texture->channels != 3)
      fail("the reference texture must have the same size as the atlas");
    // TexturedMeshModel: change_mask = |base - edited|.sum(channels) > 0.1 -> meta channel 1.
    for (size_t t = 0; t < static_cast<size_t>(n) * n; ++t) {
      float l1 = 0.f;
      for (int c = 0; c < 3; ++c)
        l1 += std::fabs(reference_texture->data[t * 3 + c] - initial_texture->data[t * 3 + c]);
      s.meta.data[t * 3 + 1] = l1 > config_.trimap.edit_change_l1 ? 1.f : 0.f;
      s.meta.data[t * 3 + 2] = s.meta.data[t * 3 + 1];  // pending until a view refines it (edit_tally.h)
    }
  }
  return s;
}

ViewResult Painter::paint_view(PaintState& state, const std::function<void(int, int)>& on_step) {
  const int v = state.next_view;
  if (v < 0 || v >= view_count()) fail("no view " + std::to_string(v) + " to paint");
  const ViewSpec& view = config_.camera.views[v];
  const int size = config_.camera.render_size;
  ViewResult result;
  result.view_index = v;
  result.direction = direction_word(view, config_.camera);
  result.texture_before = state.texture;

  // 1. Render: the raw colour (sentinel kept, for the trimap), the colour with unpainted
  //    texels as the mean (the diffusion input, from the second view on), the meta-texture.
  rasterize_into(mesh_, orbit_camera(view, config_.camera, size), frame_);
  const RasterFrame& frame = frame_;
  require_object_in_frame(frame, "view " + std::to_string(v + 1));
  const Image background = background_for(size);
  const Image rgb_raw = render_state(frame, state.texture, &background, true, true);
  const Image rgb =
      v > 0 ? render_state(frame, with_unpainted_as_mean(state.texture, trimap_), &background, true) : rgb_raw;
  // The z cache comes from the same arithmetic as the projection's own render, so residuals
  // where the old cache wins are exactly zero (the reference's Adam relies on it).
  const Image meta_render = render_state(frame, state.meta, nullptr, false);

  // 2. Trimap.
  TrimapInputs inputs = trimap_inputs_from_render(frame, rgb_raw, meta_render);
  Trimap trimap = calculate_trimap(inputs, options_.trimap_mode, trimap_);
  if (mode_.naive) {  // ablation A: every view repaints the whole object
    trimap.update = inputs.mask;
    trimap.generate = inputs.mask;
    trimap.refine = Mask(size, size, 0);
  }
  result.render = rgb;
  result.depth = inputs.depth;
  const bool too_small =
      trimap.update_pixels == 0 ||
      trimap.update_pixels < static_cast<std::size_t>(std::max(0, config_.trimap.min_update_pixels)) ||
      trimap.update_ratio < config_.trimap.min_update_ratio;
  if (options_.trimap_mode == TrimapMode::scribble_edit && too_small) {
    result.skipped = true;  // scribble editing: nothing (or too little) to repaint from here
    result.trimap = std::move(trimap);
    ++state.next_view;
    return result;
  }

  // 3. Crop to the object and build the blend masks.
  const CropBox box = get_nonzero_region(inputs.mask, config_.crop.crop_scale);
  ViewDiffusionInput input;
  input.view_index = v;
  input.direction = result.direction;
  input.rgb_crop = crop(rgb, box);
  input.depth_crop = crop(inputs.depth, box);
  input.update_crop = crop(trimap.update, box);
  const bool later_view = v > 0 || options_.trimap_mode != TrimapMode::generation;
  if (mode_.checkerboard && later_view)
    input.checker_mask = generate_checkerboard(input.update_crop, crop(trimap.refine, box), crop(trimap.generate, box),
                                               config_.guide.checkerboard_cells, config_.crop.image_size);
  input.use_inpainting = mode_.inpainting && config_.guide.use_inpainting && v > 0;
  input.blend_keep = mode_.blend_keep;

  // 4. Diffusion, 5. paste back and project into the atlas.
  result.diffusion_output = generator_.generate(
      input, on_step ? on_step : [](int, int) {});
  result.diffusion_input = input.rgb_crop;
  const Image rgb_output = paste_output(rgb, result.diffusion_output, box);

  ProjectBackInputs pb;
  pb.frame = &frame;
  pb.background = background;
  pb.target = rgb_output;
  pb.update_mask = trimap.update;
  pb.z_normals = inputs.z_normals;
  pb.vertex_mesh = colors_ == ColorTarget::vertex ? &mesh_ : nullptr;
  Image z_cache = inputs.z_cache;
  ProjectionMask mask;
  result.projection = project_back(pb, z_cache, state.texture, state.meta, config_.projection, &mask);
  result.projection_weights = mask.weights;
  if (options_.trimap_mode == TrimapMode::scribble_edit)
    mark_edits_refined(frame, trimap.update, mask.weights, state.meta);
  result.trimap = std::move(trimap);
  ++state.next_view;
  return result;
}

Image Painter::finished_texture(const PaintState& state, std::vector<std::uint8_t>* filled) const {
  Image out = state.texture;
  if (colors_ == ColorTarget::vertex) {
    std::vector<std::uint8_t> fill = fill_vertices_from_surface(mesh_, out, painted_texels(state.texture, trimap_));
    if (filled) *filled = std::move(fill);
    return out;
  }
  finish_atlas(mesh_, out, painted_texels(state.texture, trimap_), config_.atlas.gutter, filled);
  return out;
}

}  // namespace texture
