#include "core/method_config.h"

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/file_util.h"
#include "core/yaml_json.h"

namespace texture {
namespace {

// A section is read field by field so that unknown keys are reported instead of ignored.
class SectionReader {
 public:
  SectionReader(const nlohmann::json& j, std::string section) : j_(j), section_(std::move(section)) {
    if (!j_.is_object()) fail("config: section '" + section_ + "' must be an object");
  }
  template <typename T>
  void field(const char* name, T& value) {
    seen_.push_back(name);
    auto it = j_.find(name);
    if (it == j_.end()) return;
    try {
      value = it->template get<T>();
    } catch (const nlohmann::json::exception& e) {
      fail("config: " + section_ + "." + name + ": " + e.what());
    }
  }
  void finish() const {
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      bool known = false;
      for (const auto& s : seen_) known = known || s == it.key();
      if (!known) fail("config: unknown key '" + section_ + "." + it.key() + "'");
    }
  }

 private:
  const nlohmann::json& j_;
  std::string section_;
  std::vector<std::string> seen_;
};

// One list of fields per section, used for both directions.
template <typename Visit>
void visit(GeometryConfig& c, Visit&& f) {
  f("normalize_scale", c.normalize_scale);
  f("normalize_y_shift", c.normalize_y_shift);
}
template <typename Visit>
void visit(CameraConfig& c, Visit&& f) {
  f("fov_deg", c.fov_deg);
  f("look_at", c.look_at);
  f("render_size", c.render_size);
  f("views", c.views);
  f("front_half_deg", c.front_half_deg);
  f("overhead_deg", c.overhead_deg);
  f("direction_rule", c.direction_rule);
}
template <typename Visit>
void visit(TrimapConfig& c, Visit&& f) {
  f("default_color", c.default_color);
  f("sentinel_l1", c.sentinel_l1);
  f("generate_dilation", c.generate_dilation);
  f("z_update_thr", c.z_update_thr);
  f("refine_opening", c.refine_opening);
  f("object_erosion", c.object_erosion);
  f("edit_dilation", c.edit_dilation);
  f("edit_min_z", c.edit_min_z);
  f("edit_change_l1", c.edit_change_l1);
  f("min_update_pixels", c.min_update_pixels);
  f("min_update_ratio", c.min_update_ratio);
  f("edit_refine_pending", c.edit_refine_pending);
}
template <typename Visit>
void visit(CropConfig& c, Visit&& f) {
  f("crop_scale", c.crop_scale);
  f("image_size", c.image_size);
}
template <typename Visit>
void visit(GuideConfig& c, Visit&& f) {
  f("guidance_scale", c.guidance_scale);
  f("num_inference_steps", c.num_inference_steps);
  f("scheduler", c.scheduler);
  f("strength", c.strength);
  f("use_inpainting", c.use_inpainting);
  f("inpaint_first_iter", c.inpaint_first_iter);
  f("inpaint_last_iter", c.inpaint_last_iter);
  f("checkerboard_fraction", c.checkerboard_fraction);
  f("checkerboard_cells", c.checkerboard_cells);
  f("seed", c.seed);
  f("prompt", c.prompt);
  f("negative_prompt", c.negative_prompt);
  f("mode", c.mode);
  f("dtype", c.dtype);
}
template <typename Visit>
void visit(ProjectionConfig& c, Visit&& f) {
  f("solver", c.solver);
  f("target", c.target);
  f("adam_steps", c.adam_steps);
  f("lr", c.lr);
  f("beta1", c.beta1);
  f("beta2", c.beta2);
  f("eps", c.eps);
  f("mask_erosion", c.mask_erosion);
  f("mask_dilation", c.mask_dilation);
  f("blur_kernel", c.blur_kernel);
  f("blur_sigma", c.blur_sigma);
  f("strict_projection", c.strict_projection);
  f("strict_mask_threshold", c.strict_mask_threshold);
  f("strict_z_tolerance", c.strict_z_tolerance);
}
template <typename Visit>
void visit(AtlasConfig& c, Visit&& f) {
  f("texture_size", c.texture_size);
  f("gutter", c.gutter);
  f("fill", c.fill);
}
template <typename Visit>
void visit(TransferConfig& c, Visit&& f) {
  f("spectral_eigenpairs", c.spectral_eigenpairs);
  f("spectral_low_band", c.spectral_low_band);
  f("spectral_displacement", c.spectral_displacement);
  f("axis_stretch", c.axis_stretch);
  f("axis_squash", c.axis_squash);
  f("augment_probability", c.augment_probability);
  f("dataset_images_per_direction", c.dataset_images_per_direction);
  f("dataset_radius_min", c.dataset_radius_min);
  f("dataset_radius_max", c.dataset_radius_max);
  f("dataset_upper_fraction", c.dataset_upper_fraction);
  f("dataset_image_size", c.dataset_image_size);
  f("dataset_render_size", c.dataset_render_size);
  f("learning_rate", c.learning_rate);
  f("weight_decay", c.weight_decay);
  f("max_grad_norm", c.max_grad_norm);
  f("optimizer", c.optimizer);
  f("train_batch_size", c.train_batch_size);
  f("max_train_steps", c.max_train_steps);
  f("texture_token", c.texture_token);
  f("init_word", c.init_word);
  f("photo_saliency_threshold", c.photo_saliency_threshold);
  f("photo_mask_min_coverage", c.photo_mask_min_coverage);
  f("photo_mask_max_coverage", c.photo_mask_max_coverage);
  f("photo_scale_min", c.photo_scale_min);
  f("photo_scale_max", c.photo_scale_max);
  f("photo_crop_probability", c.photo_crop_probability);
  f("photo_crop_min", c.photo_crop_min);
}

template <typename Visit>
void visit(CoverageConfig& c, Visit&& f) {
  f("views", c.views);
  f("max_extra_views", c.max_extra_views);
  f("unseen_target", c.unseen_target);
  f("grazing_target", c.grazing_target);
  f("grazing_cos", c.grazing_cos);
  f("grazing_weight", c.grazing_weight);
  f("face_on_cos", c.face_on_cos);
  f("face_on_weight", c.face_on_weight);
  f("min_view_gain", c.min_view_gain);
  f("samples", c.samples);
  f("candidate_directions", c.candidate_directions);
  f("candidate_distances", c.candidate_distances);
  f("refine_rings", c.refine_rings);
  f("refine_min_improvement", c.refine_min_improvement);
  f("selection_render_size", c.selection_render_size);
  f("enclosure_directions", c.enclosure_directions);
  f("enclosure_distances", c.enclosure_distances);
  f("enclosure_render_size", c.enclosure_render_size);
}

template <typename Visit>
void visit(DiffusionConfig& c, Visit&& f) {
  f("cache_interval", c.cache_interval);
  f("cache_branch", c.cache_branch);
  f("vae", c.vae);
}

template <typename Section>
nlohmann::json section_to_json(const Section& s) {
  nlohmann::json j = nlohmann::json::object();
  visit(const_cast<Section&>(s), [&](const char* name, const auto& v) { j[name] = v; });
  return j;
}

template <typename Section>
void section_from_json(const nlohmann::json& j, const char* name, Section& s) {
  auto it = j.find(name);
  if (it == j.end()) return;
  SectionReader reader(*it, name);
  visit(s, [&](const char* field, auto& v) { reader.field(field, v); });
  reader.finish();
}

}  // namespace

void to_json(nlohmann::json& j, const ViewSpec& v) {
  j = nlohmann::json{{"azimuth_deg", v.azimuth_deg}, {"polar_deg", v.polar_deg}, {"radius", v.radius}};
}
void from_json(const nlohmann::json& j, ViewSpec& v) {
  if (j.is_array()) {  // [azimuth, polar, radius] shorthand
    if (j.size() != 3) fail("config: a view is [azimuth, polar, radius]");
    v = {j[0].get<float>(), j[1].get<float>(), j[2].get<float>()};
    return;
  }
  SectionReader r(j, "view");
  r.field("azimuth_deg", v.azimuth_deg);
  r.field("polar_deg", v.polar_deg);
  r.field("radius", v.radius);
  r.finish();
}

void to_json(nlohmann::json& j, const MethodConfig& c) {
  j = nlohmann::json{{"geometry", section_to_json(c.geometry)}, {"camera", section_to_json(c.camera)},
                     {"trimap", section_to_json(c.trimap)},     {"crop", section_to_json(c.crop)},
                     {"guide", section_to_json(c.guide)},       {"projection", section_to_json(c.projection)},
                     {"atlas", section_to_json(c.atlas)}};
  j["transfer"] = section_to_json(c.transfer);
  j["coverage"] = section_to_json(c.coverage);
  j["diffusion"] = section_to_json(c.diffusion);
}

void from_json(const nlohmann::json& j, MethodConfig& c) {
  if (!j.is_object()) fail("config: the top level must be an object");
  static const char* sections[] = {"geometry",   "camera", "trimap",   "crop",     "guide",
                                   "projection", "atlas",  "transfer", "coverage", "diffusion"};
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool known = false;
    for (const char* s : sections) known = known || it.key() == s;
    if (!known) fail("config: unknown section '" + it.key() + "'");
  }
  section_from_json(j, "geometry", c.geometry);
  section_from_json(j, "camera", c.camera);
  section_from_json(j, "trimap", c.trimap);
  section_from_json(j, "crop", c.crop);
  section_from_json(j, "guide", c.guide);
  section_from_json(j, "projection", c.projection);
  section_from_json(j, "atlas", c.atlas);
  section_from_json(j, "transfer", c.transfer);
  section_from_json(j, "coverage", c.coverage);
  section_from_json(j, "diffusion", c.diffusion);
  if (c.diffusion.cache_interval < 1)
    fail("config: diffusion.cache_interval must be >= 1 (1 = off), got " + std::to_string(c.diffusion.cache_interval));
  if (c.diffusion.cache_branch < 0)
    fail("config: diffusion.cache_branch must be >= 0, got " + std::to_string(c.diffusion.cache_branch));
  if (c.diffusion.vae != "full" && c.diffusion.vae != "tiny")
    fail("config: diffusion.vae must be full or tiny, got '" + c.diffusion.vae + "'");
}

void apply_fast_preset(MethodConfig& c) {
  c.diffusion.cache_interval = 3;
  c.diffusion.cache_branch = 0;
  c.guide.scheduler = "dpmsolver++";
  c.guide.num_inference_steps = 15;
}

MethodConfig load_method_config(const std::string& path) {
  const std::string text = read_file_text(path);
  nlohmann::json j;
  const bool yaml =
      path.size() > 5 && (path.substr(path.size() - 5) == ".yaml" || path.substr(path.size() - 4) == ".yml");
  if (yaml) {
    j = yaml_to_json(text, path);
  } else {
    try {
      j = nlohmann::json::parse(text);
    } catch (const nlohmann::json::parse_error& e) {
      fail_file(path, std::string("not valid JSON: ") + e.what());
    }
  }
  MethodConfig c;
  try {
    from_json(j, c);
  } catch (const Error& e) {
    fail_file(path, e.what());
  }
  return c;
}

std::string method_config_to_string(const MethodConfig& c) {
  nlohmann::json j;
  to_json(j, c);
  return j.dump(2);
}

}  // namespace texture
