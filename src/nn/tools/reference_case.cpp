#include "nn/tools/reference_case.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>

#include "core/error.h"
#include "core/method_config.h"
#include "image/ops.h"
#include "paint/checkerboard.h"
#include "paint/crop.h"
#include "paint/depth_prep.h"
#include "paint/projection.h"
#include "nn/adam/projection_adam.h"
#include "paint/texel_taps.h"
#include "paint/trimap.h"

namespace texture {
namespace {

// (channels, height, width) of an image-like tensor.
void image_dims(const TensorView& t, int& c, int& h, int& w) {
  const auto& s = t.shape;
  if (s.size() == 4 && s[0] == 1) { c = int(s[1]); h = int(s[2]); w = int(s[3]); }
  else if (s.size() == 3) { c = int(s[0]); h = int(s[1]); w = int(s[2]); }
  else if (s.size() == 2) { c = 1; h = int(s[0]); w = int(s[1]); }
  else fail(t.name + ": expected an image tensor [1,C,H,W], [C,H,W] or [H,W]");
  if (c < 1 || h < 1 || w < 1 || c > 64 || h > 65536 || w > 65536) fail(t.name + ": bad image shape");
}

float scalar_f(const SafetensorsFile& f, const std::string& name) {
  const auto v = f.get(name).to_f64();
  if (v.size() != 1) fail(f.path() + ": " + name + " must be a scalar");
  return static_cast<float>(v[0]);
}
std::int64_t scalar_i(const SafetensorsFile& f, const std::string& name) {
  const auto v = f.get(name).to_i64();
  if (v.size() != 1) fail(f.path() + ": " + name + " must be a scalar");
  return v[0];
}

Image tensor_image(const SafetensorsFile& f, const std::string& name) {
  try {
    return image_from_tensor(f.get(name));
  } catch (const Error& e) {
    fail(f.path() + ": " + e.what());
  }
}
Mask tensor_mask(const SafetensorsFile& f, const std::string& name) {
  try {
    return mask_from_tensor(f.get(name));
  } catch (const Error& e) {
    fail(f.path() + ": " + e.what());
  }
}

Image channel(const Image& img, int c) {
  Image out(img.width, img.height, 1);
  for (std::size_t i = 0; i < out.data.size(); ++i) out.data[i] = img.data[i * img.channels + c];
  return out;
}

void add_scalar_f32(SafetensorsWriter& w, const std::string& name, float v) { w.add_f32(name, {1}, {v}); }

// TexturedMeshModel.render(use_median=True): default-colour texels (L1 < 0.1) take the mean of
// all other texels (the reference calls it the median). NaN when nothing is painted, as there.
Image replace_default_by_mean(const Image& tex, const std::array<float, 3>& dc, float l1) {
  std::vector<char> is_default(static_cast<std::size_t>(tex.width) * tex.height);
  double sum[3] = {0, 0, 0};
  std::size_t n = 0;
  for (std::size_t i = 0; i < is_default.size(); ++i) {
    const float* p = &tex.data[3 * i];
    float d = std::fabs(p[0] - dc[0]);
    d += std::fabs(p[1] - dc[1]);
    d += std::fabs(p[2] - dc[2]);
    is_default[i] = d < l1;
    if (!is_default[i]) {
      for (int c = 0; c < 3; ++c) sum[c] += p[c];
      ++n;
    }
  }
  Image out = tex;
  for (std::size_t i = 0; i < is_default.size(); ++i)
    if (is_default[i])
      for (int c = 0; c < 3; ++c) out.data[3 * i + c] = static_cast<float>(sum[c] / static_cast<double>(n));
  return out;
}

}  // namespace

Image image_from_tensor(const TensorView& t) {
  int c, h, w;
  image_dims(t, c, h, w);
  const auto v = t.to_f32();
  Image img(w, h, c);
  for (int ch = 0; ch < c; ++ch)
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) img.at(x, y, ch) = v[(static_cast<std::size_t>(ch) * h + y) * w + x];
  return img;
}

Mask mask_from_tensor(const TensorView& t) {
  int c, h, w;
  image_dims(t, c, h, w);
  if (c != 1) fail(t.name + ": a mask must have one channel");
  const auto v = t.to_f64();
  Mask m(w, h);
  for (std::size_t i = 0; i < m.size(); ++i) m.data[i] = v[i] != 0.0;
  return m;
}

RasterFrame frame_from_render_cache(const SafetensorsFile& f) {
  const auto& uv_t = f.get("render_cache.uv_features");
  const auto& idx_t = f.get("render_cache.face_idx");
  const auto& n_t = f.get("render_cache.face_normals");
  const auto& d_t = f.get("render_cache.depth_map");
  if (uv_t.shape.size() != 4 || uv_t.shape[0] != 1 || uv_t.shape[3] != 2) fail(f.path() + ": uv_features must be [1,H,W,2]");
  const int h = int(uv_t.shape[1]), w = int(uv_t.shape[2]);
  if (h < 1 || w < 1) fail(f.path() + ": empty render cache");
  if (idx_t.shape != std::vector<std::int64_t>{1, h, w}) fail(f.path() + ": face_idx must be [1,H,W]");
  if (d_t.shape != std::vector<std::int64_t>{1, h, w, 1}) fail(f.path() + ": depth_map must be [1,H,W,1]");
  if (n_t.shape.size() != 3 || n_t.shape[0] != 1 || n_t.shape[2] != 3 || n_t.shape[1] < 1)
    fail(f.path() + ": face_normals must be [1,F,3]");
  const std::int64_t faces = n_t.shape[1];
  const auto uv = uv_t.to_f32();
  const auto idx = idx_t.to_i64();
  const auto normals = n_t.to_f32();
  const auto depth = d_t.to_f32();
  RasterFrame fr;
  fr.width = w;
  fr.height = h;
  fr.face_id.resize(fr.pixels());
  fr.uv = uv;
  fr.depth = depth;
  fr.view_depth.assign(fr.pixels(), 0.f);
  fr.normal_z.resize(fr.pixels());
  fr.mask.resize(fr.pixels());
  fr.barycentric.assign(3 * fr.pixels(), 0.f);
  for (std::size_t i = 0; i < fr.pixels(); ++i) {
    const std::int64_t k = idx[i];
    if (k < -faces || k >= faces) fail(f.path() + ": face_idx out of range");
    fr.face_id[i] = static_cast<std::int32_t>(k < 0 ? -1 : k);
    fr.mask[i] = k > -1;
    // torch indexing: -1 is the last face, which is what the reference's normals image holds.
    fr.normal_z[i] = normals[static_cast<std::size_t>((k + faces) % faces) * 3 + 2];
  }
  return fr;
}

void add_image(SafetensorsWriter& w, const std::string& name, const Image& img) {
  std::vector<float> v(img.data.size());
  for (int c = 0; c < img.channels; ++c)
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x)
        v[(static_cast<std::size_t>(c) * img.height + y) * img.width + x] = img.at(x, y, c);
  w.add_f32(name, {1, img.channels, img.height, img.width}, v);
}

void add_mask(SafetensorsWriter& w, const std::string& name, const Mask& m, bool batch_dims) {
  if (batch_dims) w.add_u8(name, {1, 1, m.height, m.width}, m.data);
  else w.add_u8(name, {m.height, m.width}, m.data);
}

void run_trimap_case(const SafetensorsFile& in, SafetensorsWriter& out) {
  TrimapConfig cfg = MethodConfig().trimap;
  cfg.z_update_thr = scalar_f(in, "z_update_thr");
  const auto dc = in.get("default_color").to_f32();
  if (dc.size() != 3) fail(in.path() + ": default_color must have 3 values");
  cfg.default_color = {dc[0], dc[1], dc[2]};
  TrimapInputs ti;
  ti.rgb_raw = tensor_image(in, "rgb_render_raw");
  ti.depth = tensor_image(in, "depth_render");
  ti.z_normals = tensor_image(in, "z_normals");
  const Image cache = tensor_image(in, "z_normals_cache");
  ti.z_cache = channel(cache, 0);
  ti.edited = tensor_image(in, "edited_mask");
  ti.mask = tensor_mask(in, "mask");
  const TrimapMode mode = trimap_mode(scalar_i(in, "has_initial_texture") != 0, scalar_i(in, "has_reference_texture") != 0);
  const Trimap t = calculate_trimap(ti, mode, cfg);
  add_mask(out, "update_mask", t.update);
  add_mask(out, "generate_mask", t.generate);
  add_mask(out, "refine_mask", t.refine);
  add_mask(out, "intermediate.exact_generate_mask", t.exact_generate);
  add_mask(out, "intermediate.object_mask_eroded", t.object_eroded);
  if (mode == TrimapMode::scribble_edit) add_mask(out, "intermediate.refine_dilated31", t.refine_dilated);
  add_mask(out, "intermediate.refine_opened_in", t.refine_opened_in);
  add_mask(out, "intermediate.refine_eroded5", t.refine_eroded);
  add_scalar_f32(out, "update_ratio", t.update_ratio);
}

void run_checkerboard_case(const SafetensorsFile& in, SafetensorsWriter& out) {
  const MethodConfig cfg;
  const Mask board = generate_checkerboard(tensor_mask(in, "update_mask_inner"), tensor_mask(in, "improve_z_mask_inner"),
                                           tensor_mask(in, "update_mask_base_inner"), cfg.guide.checkerboard_cells,
                                           cfg.crop.image_size);
  add_mask(out, "checker_mask", board);
}

void run_crop_case(const SafetensorsFile& in, SafetensorsWriter& out) {
  const MethodConfig cfg;
  int cases = 0;
  for (int i = 0; in.find("mask." + std::to_string(i)); ++i, ++cases) {
    const std::string k = std::to_string(i);
    const CropBox b = get_nonzero_region(tensor_mask(in, "mask." + k), cfg.crop.crop_scale);
    out.add_i64("box." + k, {4}, {b.min_h, b.min_w, b.max_h, b.max_w});
  }
  if (cases == 0) fail(in.path() + ": no mask.0 in the case");
}

void run_depth_prep_case(const SafetensorsFile& in, SafetensorsWriter& out) {
  int cases = 0;
  for (int i = 0; in.find("depth." + std::to_string(i)); ++i, ++cases) {
    const std::string k = std::to_string(i);
    // The latent size is the call's parameter; the case file records it only as the shape of
    // its expected output (64, 64, 32 in set A), or as latent_size.N when present.
    int latent = 0;
    if (in.find("latent_size." + k)) latent = static_cast<int>(scalar_i(in, "latent_size." + k));
    else if (const TensorView* e = in.find("depth_mask." + k); e && e->shape.size() == 4) latent = static_cast<int>(e->shape[3]);
    if (latent < 1 || latent > 4096) fail(in.path() + ": no latent size for depth." + k);
    add_image(out, "depth_mask." + k, prepare_depth(tensor_image(in, "depth." + k), latent));
  }
  if (cases == 0) fail(in.path() + ": no depth.0 in the case");
}

void run_project_back_case(const SafetensorsFile& in, SafetensorsWriter& out, const std::string& solver) {
  MethodConfig mc;
  ProjectionConfig cfg = mc.projection;
  cfg.strict_projection = scalar_i(in, "strict_projection") != 0;
  const RasterFrame frame = frame_from_render_cache(in);
  Image texture = tensor_image(in, "texture_img");
  Image meta_texture = tensor_image(in, "meta_texture_img");
  const Image background = tensor_image(in, "background");
  if (texture.channels != 3) fail(in.path() + ": texture_img must have 3 channels");

  // paint_viewpoint's renders of this view, from our own cache render (the stored ones are
  // written back under check.* for comparison): the use_median render the crop is taken
  // from, the z-normals, and the meta render that becomes the z cache.
  const Image median_tex = replace_default_by_mean(texture, mc.trimap.default_color, mc.trimap.sentinel_l1);
  const Image rgb_render = render_from_frame(frame, median_tex, &background, true);
  Image z_cache = render_from_frame(frame, meta_texture, nullptr, false);
  for (float& v : z_cache.data) v = std::min(std::max(v, 0.f), 1.f);
  Image z_normals(frame.width, frame.height, 1);
  for (std::size_t i = 0; i < frame.pixels(); ++i) z_normals.data[i] = std::min(std::max(frame.normal_z[i], 0.f), 1.f);
  Mask object(frame.width, frame.height);
  for (std::size_t i = 0; i < frame.pixels(); ++i) object.data[i] = frame.mask[i];
  add_image(out, "check.rgb_render", rgb_render);
  add_image(out, "check.z_normals_cache", z_cache);
  add_image(out, "check.z_normals", z_normals);
  add_mask(out, "check.object_mask", object);

  const auto box_v = in.get("crop_box").to_i64();
  if (box_v.size() != 4) fail(in.path() + ": crop_box must have 4 values");
  const CropBox box = get_nonzero_region(object, mc.crop.crop_scale);
  out.add_i64("check.crop_box", {4}, {box.min_h, box.min_w, box.max_h, box.max_w});
  const Image rgb_output = paste_output(rgb_render, tensor_image(in, "diffusion_output"), box);
  add_image(out, "rgb_output", rgb_output);

  const Mask update = tensor_mask(in, "update_mask");
  ProjectionConfig nonstrict = cfg;
  nonstrict.strict_projection = false;
  add_image(out, "render_update_mask_nonstrict", projection_mask(object, update, z_normals, z_cache, nonstrict).weights);

  ProjectionMask m = projection_mask(object, update, z_normals, z_cache, cfg);
  update_z_cache(z_cache, z_normals);
  add_mask(out, "intermediate.object_mask_eroded", m.object_eroded);
  add_mask(out, "intermediate.render_update_mask", m.render_update_mask);
  add_mask(out, "intermediate.dilated", m.dilated);
  add_image(out, "intermediate.blurred", m.blurred);
  add_image(out, "render_update_mask", m.weights);
  add_image(out, "z_normals_cache_updated", z_cache);

  ProjectionProblem p;
  p.frame = &frame;
  p.background = background;
  p.target = rgb_output;
  p.weights = m.weights;
  p.z_cache = z_cache;
  ProjectionResult r;
  if (solver == "adam") {
    AdamOptions opt = adam_options_from_config(cfg);
    opt.lr = in.get("lr").to_f64().at(0);
    opt.snapshot_steps = {10, 50};
    std::map<int, AdamSnapshot> snaps;
    r = solve_projection_adam(p, texture, meta_texture, opt, &snaps);
    out.add_f32("loss_curve", {static_cast<std::int64_t>(r.loss_curve.size())}, r.loss_curve);
    for (int k : opt.snapshot_steps) {
      if (!snaps.count(k)) continue;
      add_image(out, "intermediate.texture_img_after" + std::to_string(k), snaps[k].texture);
      add_image(out, "intermediate.meta_texture_img_after" + std::to_string(k), snaps[k].meta_texture);
    }
  } else if (solver == "direct") {
    r = solve_projection_direct(p, texture, meta_texture);
  } else {
    fail("project-back: unknown solver '" + solver + "' (direct or adam)");
  }
  add_image(out, "fitted_texture_img", texture);
  add_image(out, "fitted_meta_texture_img", meta_texture);
  add_image(out, "rgb_render_last", r.rgb_render);
  add_image(out, "current_z_normals_last", r.meta_render);
  out.add_f32("solver.loss", {3}, {float(r.loss.rgb), float(r.loss.meta), float(r.loss.total())});
  out.add_f32("solver.seconds", {1}, {float(r.seconds)});
  out.add_i64("solver.iterations", {1}, {r.iterations});
  out.set_metadata("solver", solver);
}

}  // namespace texture
