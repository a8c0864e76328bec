#include "pipeline/paint_request.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "core/error.h"
#include "image/image_io.h"
#include "models/model_folder.h"
#include "paint/vertex_colors.h"
#include "render/camera.h"

namespace texture {

bool parse_color(const std::string& text, std::array<float, 3>& rgb) {
  if (text == "white") return rgb = {1, 1, 1}, true;
  if (text == "black") return rgb = {0, 0, 0}, true;
  if (text == "green") return rgb = {0, 0.8f, 0}, true;  // the reference's use_background_color
  if (text == "grey" || text == "gray") return rgb = {0.5f, 0.5f, 0.5f}, true;
  if (text.size() == 7 && text[0] == '#') {
    for (int c = 0; c < 3; ++c) {
      const std::string hex = text.substr(1 + 2 * c, 2);
      char* end = nullptr;
      const long v = std::strtol(hex.c_str(), &end, 16);
      if (*end != '\0') return false;
      rgb[c] = static_cast<float>(v) / 255.f;
    }
    return true;
  }
  std::stringstream ss(text);
  std::string part;
  std::vector<float> values;
  while (std::getline(ss, part, ',')) {
    try {
      size_t used = 0;
      values.push_back(std::stof(part, &used));
      if (used != part.size()) return false;
    } catch (const std::exception&) {
      return false;
    }
  }
  if (values.size() != 3) return false;
  const bool bytes = values[0] > 1 || values[1] > 1 || values[2] > 1;
  for (int c = 0; c < 3; ++c) {
    if (values[c] < 0 || values[c] > 255) return false;
    rgb[c] = bytes ? values[c] / 255.f : values[c];
  }
  return true;
}

MethodConfig resolve_paint_config(const PaintRequest& o, const MethodConfig* base) {
  MethodConfig c = !o.config_file.empty() ? load_method_config(o.config_file) : base ? *base : MethodConfig{};
  if (o.fast) {  // first, so that --steps / --scheduler given with it still win
    apply_fast_preset(c);
    c.diffusion.vae = tiny_autoencoder_available(o.tiny_vae) ? "tiny" : "full";
    if (c.diffusion.vae == "full")
      std::fprintf(stderr,
                   "note: --fast: no tiny autoencoder (give --tiny-vae DIR, or put %s in the Hugging Face "
                   "cache): the full VAE encodes and decodes\n",
                   models::kTinyAutoencoderRepo);
  }
  if (!o.tiny_vae.empty()) c.diffusion.vae = "tiny";
  if (o.prompt) c.guide.prompt = *o.prompt;
  if (o.negative_prompt) c.guide.negative_prompt = *o.negative_prompt;
  if (o.mode) c.guide.mode = *o.mode;
  if (o.dtype) c.guide.dtype = *o.dtype;
  if (o.solver) c.projection.solver = *o.solver;
  if (o.colors) c.projection.target = *o.colors;
  if (o.scheduler) c.guide.scheduler = *o.scheduler;
  if (o.seed) c.guide.seed = *o.seed;
  if (o.steps) c.guide.num_inference_steps = *o.steps;
  if (o.guidance) c.guide.guidance_scale = *o.guidance;
  if (o.texture_size) c.atlas.texture_size = *o.texture_size;
  if (o.render_size) c.camera.render_size = *o.render_size;
  if (!o.view_list.empty()) c.camera.views = o.view_list;
  if (o.views == "auto" || o.views == "fixed")
    c.coverage.views = o.views;
  else if (!o.views.empty())
    c.camera.views = parse_view_list(o.views);
  if (o.max_extra_views) c.coverage.max_extra_views = *o.max_extra_views;
  if (c.coverage.views != "fixed" && c.coverage.views != "auto")
    fail("coverage.views '" + c.coverage.views + "': expected fixed or auto");
  if (c.coverage.max_extra_views < 0 || c.coverage.max_extra_views > 100) fail("--max-extra-views must be in [0, 100]");

  parse_paint_mode(c.guide.mode);  // validates
  if (c.projection.solver != "direct" && c.projection.solver != "adam")
    fail("--solver " + c.projection.solver + ": expected direct or adam");
  require_solver_for_target(c.projection);  // and that --colors is atlas or vertex
  if (c.projection.target == "vertex" && o.unwrap) fail("--unwrap makes an atlas; --colors vertex needs none");
  if (c.guide.num_inference_steps < 1 || c.guide.num_inference_steps > 1000) fail("--steps must be between 1 and 1000");
  const int t = c.atlas.texture_size;
  if (t < 16 || t > 8192 || (t & (t - 1)) != 0) fail("--texture-size must be a power of two in [16, 8192]");
  if (c.camera.render_size < 32 || c.camera.render_size > 8192) fail("--render-size must be in [32, 8192]");
  return c;
}

bool tiny_autoencoder_available(const std::string& tiny_vae) {
  if (!tiny_vae.empty()) {
    models::resolve_model_location(tiny_vae);  // a --tiny-vae that is not there is an error
    return true;
  }
  try {
    models::resolve_model_location(models::kTinyAutoencoderRepo);
    return true;
  } catch (const Error&) {
    return false;
  }
}

PainterOptions painter_options(const PaintRequest& o, const MethodConfig& config) {
  PainterOptions p;
  if (!o.background.empty()) {
    std::array<float, 3> rgb;
    if (parse_color(o.background, rgb))
      p.background_color = rgb;
    else
      p.background_image = load_image_rgb(o.background);
  }
  return p;
}

RunFolder resolve_run_folder(const PaintRequest& o, const std::string& command) {
  RunFolder run;
  run.resume = !o.resume_dir.empty();
  run.dir = run.resume ? o.resume_dir : o.run_dir;
  if (run.dir.empty()) fail(command + ": give the run folder with -o RUN_DIR (or --resume RUN_DIR)");
  run.config = run.resume ? load_method_config((std::filesystem::path(run.dir) / "config.json").string())
                          : resolve_paint_config(o);
  if (run.config.guide.prompt.empty()) fail(command + ": --prompt is required");
  return run;
}

PaintJob paint_job(const PaintRequest& o, const RunFolder& run) {
  PaintJob job;
  job.run_dir = run.dir;
  job.resume = run.resume;
  job.stop_after_views = o.stop_after;
  job.mode = parse_paint_mode(run.config.guide.mode);
  job.painter = painter_options(o, run.config);
  job.turntable_frames = o.turntable_frames;
  job.save_view_images = !o.no_view_images;
  job.quiet = o.quiet;
  job.progress_json = o.progress == "json";
  return job;
}

DiffusionModelPaths diffusion_model_paths(const PaintRequest& o) {
  return DiffusionModelPaths{o.depth_model, o.inpaint_model, o.concept_dir, o.tiny_vae};
}

}  // namespace texture
