// Options shared by `texture paint`, `texture edit` and `texture demo`. Each flag is a key of
// MethodConfig (core/method_config.h): a --config file is read first, flags given on the
// command line override it, and the effective config is saved into the run folder.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/method_config.h"
#include "nn/diffusion_generator.h"
#include "pipeline/paint_run.h"
#include "pipeline/painter.h"

namespace CLI {
class App;
}

namespace texture::cli {

struct PaintCliOptions {
  std::string mesh;
  std::string run_dir;
  std::string resume_dir;
  std::string config_file;
  std::string depth_model = "stabilityai/stable-diffusion-2-depth";
  std::string inpaint_model = "stabilityai/stable-diffusion-2-inpainting";
  std::string concept_dir;  // --concept: a folder from `texture learn`
  std::string up = "y";
  std::string background;  // IMAGE path or COLOR
  std::string views;       // "AZ,POLAR,R;..." or a file with one view per line, or auto / fixed
  bool unwrap = false;
  bool no_view_images = false;
  bool quiet = false;
  std::string progress = "text";      // --progress text | json
  bool allow_external_files = false;  // --allow-external-files (glTF URIs outside its folder)
  bool fast = false;                  // --fast: core/method_config.h apply_fast_preset + the tiny VAE if found
  std::string tiny_vae;               // --tiny-vae DIR (sets diffusion.vae tiny)
  int stop_after = -1;
  int turntable_frames = 8;
  // Config overrides (set only when given).
  std::optional<std::string> prompt, negative_prompt, mode, dtype, solver, scheduler, colors;
  std::optional<long long> seed;
  std::optional<int> steps, texture_size, render_size;
  std::optional<int> max_extra_views;  // coverage.max_extra_views (--views auto)
  std::optional<float> guidance;
};

void add_paint_options(CLI::App& cmd, PaintCliOptions& o, bool with_mesh_and_output = true);
// Config file (else `base`, else the defaults) + overrides; validates values a user can get wrong.
MethodConfig resolve_paint_config(const PaintCliOptions& o, const MethodConfig* base = nullptr);
// "white", "#RRGGBB", "R,G,B" (0-1 or 0-255) -> colour; anything else is an image path.
bool parse_color(const std::string& text, std::array<float, 3>& rgb);
// --tiny-vae DIR exists (else an Error), or without it madebyollin/taesd is in the HF cache.
bool tiny_autoencoder_available(const std::string& tiny_vae);
PainterOptions painter_options(const PaintCliOptions& o, const MethodConfig& config);
// The models the generator loads: --depth-model, --inpaint-model and --concept.
DiffusionModelPaths diffusion_model_paths(const PaintCliOptions& o);

// The run folder (-o, or --resume) and the config of the run: a resumed run continues with the
// config it started with, so it ends exactly as an uninterrupted one would.
struct RunFolder {
  std::string dir;
  bool resume = false;
  MethodConfig config;
};
RunFolder resolve_run_folder(const PaintCliOptions& o, const std::string& command);
// The PaintJob the options describe (run folder, stop, mode, background, outputs).
PaintJob paint_job(const PaintCliOptions& o, const RunFolder& run);

}  // namespace texture::cli
