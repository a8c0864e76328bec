// What a paint or edit run is asked for: the settings `texture paint` / `edit` / `demo` /
// `batch` take as flags and the library's paint() / edit() as fields, and how they become the
// run's MethodConfig (core/method_config.h: a --config file first, then each setting given).
// Torch-free, so that the rules are the same for every caller (pipeline/run_plan.h).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "core/method_config.h"
#include "pipeline/paint_run.h"
#include "pipeline/painter.h"
#include "pipeline/run_models.h"

namespace texture {

struct PaintRequest {
  std::string mesh;
  std::string run_dir;
  std::string resume_dir;
  std::string config_file;
  std::string depth_model = "stabilityai/stable-diffusion-2-depth";
  std::string inpaint_model = "stabilityai/stable-diffusion-2-inpainting";
  std::string concept_dir;  // a folder from `texture learn`
  std::string up = "y";
  std::string background;           // IMAGE path or COLOR
  std::string views;                // "AZ,POLAR,R;..." or a file with one view per line, or auto / fixed
  std::vector<ViewSpec> view_list;  // the library's views (used when not empty)
  bool unwrap = false;
  bool no_view_images = false;
  bool quiet = false;
  std::string progress = "text";      // text | json (JSON lines on stderr)
  bool allow_external_files = false;  // glTF URIs outside its folder
  bool fast = false;                  // core/method_config.h apply_fast_preset + the tiny VAE if found
  std::string tiny_vae;               // a TAESD folder or repo id (sets diffusion.vae tiny)
  int stop_after = -1;
  int turntable_frames = 8;
  // Config overrides (set only when given).
  std::optional<std::string> prompt, negative_prompt, mode, dtype, solver, scheduler, colors;
  std::optional<long long> seed;
  std::optional<int> steps, texture_size, render_size;
  std::optional<int> max_extra_views;  // coverage.max_extra_views (--views auto)
  std::optional<float> guidance;
};

// Config file (else `base`, else the defaults) + overrides; validates values a user can get wrong.
MethodConfig resolve_paint_config(const PaintRequest& o, const MethodConfig* base = nullptr);
// "white", "#RRGGBB", "R,G,B" (0-1 or 0-255) -> colour; anything else is an image path.
bool parse_color(const std::string& text, std::array<float, 3>& rgb);
// The tiny autoencoder `tiny_vae` exists (else an Error), or without one madebyollin/taesd is in
// the HF cache.
bool tiny_autoencoder_available(const std::string& tiny_vae);
PainterOptions painter_options(const PaintRequest& o, const MethodConfig& config);
// The models the generator loads: the depth model, the inpainting model and the concept.
DiffusionModelPaths diffusion_model_paths(const PaintRequest& o);

// The run folder (-o, or --resume) and the config of the run: a resumed run continues with the
// config it started with, so it ends exactly as an uninterrupted one would.
struct RunFolder {
  std::string dir;
  bool resume = false;
  MethodConfig config;
};
RunFolder resolve_run_folder(const PaintRequest& o, const std::string& command);
// The PaintJob the request describes (run folder, stop, mode, background, outputs).
PaintJob paint_job(const PaintRequest& o, const RunFolder& run);

}  // namespace texture
