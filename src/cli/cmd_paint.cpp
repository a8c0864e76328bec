// `texture paint MESH --prompt TEXT -o RUN_DIR`: TEXTure's painting (METHOD.md s4).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>

#include "cli/paint_options.h"
#include "cli/registry.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "pipeline/diffusion_generator.h"
#include "pipeline/paint_run.h"

namespace fs = std::filesystem;

namespace texture::cli {
namespace {

void print_outcome(const PaintOutcome& outcome, const fs::path& run_dir, bool quiet) {
  if (quiet) return;
  std::fprintf(stderr, "paint: %d view(s) in %.1f s (diffusion %.1f s, projection %.1f s, other %.1f s)\n",
               outcome.views_painted, outcome.seconds, outcome.seconds_by_stage.at("diffusion"),
               outcome.seconds_by_stage.at("projection"), outcome.seconds_by_stage.at("other"));
  if (outcome.complete)
    std::printf("%s\n", (run_dir / "mesh.glb").string().c_str());
}

void run(const PaintCliOptions& o) {
  install_interrupt_handler();
  const bool resume = !o.resume_dir.empty();
  const fs::path run_dir = resume ? o.resume_dir : o.run_dir;
  if (run_dir.empty()) fail("paint: give the run folder with -o RUN_DIR (or --resume RUN_DIR)");
  // A resumed run continues with the config it started with, so it ends exactly as an
  // uninterrupted one would.
  const MethodConfig config =
      resume ? load_method_config((run_dir / "config.json").string()) : resolve_paint_config(o);
  if (config.guide.prompt.empty()) fail("paint: --prompt is required");
  const PreparedMesh mesh = prepare_mesh(o.mesh, MeshLoadOptions{o.up, false}, config, o.unwrap);
  DiffusionViewGenerator generator(config, {o.depth_model, o.inpaint_model});
  if (!o.quiet) std::fprintf(stderr, "%s", generator.describe().c_str());

  PaintJob job;
  job.run_dir = run_dir;
  job.resume = resume;
  job.stop_after_views = o.stop_after;
  job.mode = parse_paint_mode(config.guide.mode);
  job.painter = painter_options(o, config);
  job.turntable_frames = o.turntable_frames;
  job.save_view_images = !o.no_view_images;
  job.quiet = o.quiet;
  print_outcome(run_paint_job(mesh, config, job, generator), run_dir, o.quiet);
}

void setup(CLI::App& app) {
  auto options = std::make_shared<PaintCliOptions>();
  auto* cmd = app.add_subcommand("paint", "Paint a texture for a mesh from a text prompt (TEXTure)");
  add_paint_options(*cmd, *options);
  cmd->callback([options] { run(*options); });
}

TEXTURE_COMMAND("paint", setup);

}  // namespace
}  // namespace texture::cli
