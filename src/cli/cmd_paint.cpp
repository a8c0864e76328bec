// `texture paint MESH --prompt TEXT -o RUN_DIR`: TEXTure's painting (METHOD.md s4).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "cli/paint_options.h"
#include "cli/network_commands.h"
#include "cli/registry.h"
#include "cli/run_state.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "nn/diffusion/runtime.h"
#include "nn/diffusion_generator.h"
#include "pipeline/paint_run.h"
#include "pipeline/planned_runs.h"

namespace fs = std::filesystem;

namespace texture::cli {
namespace {

void print_outcome(const PaintOutcome& outcome, const DiffusionViewGenerator& generator, const fs::path& run_dir,
                   bool quiet) {
  if (quiet) return;
  std::fprintf(stderr, "paint: %d view(s) in %.1f s (diffusion %.1f s, projection %.1f s, other %.1f s)\n",
               outcome.views_painted, outcome.seconds, outcome.seconds_by_stage.at("diffusion"),
               outcome.seconds_by_stage.at("projection"), outcome.seconds_by_stage.at("other"));
  auto part = [parts = generator.seconds_by_part()](const char* name) {
    const auto it = parts.find(name);
    return it == parts.end() ? 0.0 : it->second;
  };
  std::fprintf(stderr, "paint: diffusion = UNet loop %.1f s + VAE %.1f s + text encoder %.1f s + tensors %.1f s\n",
               part("unet_loop"), part("vae"), part("text_encoder"), part("sampling_other"));
  if (part("unet_cached") > 0)
    std::fprintf(stderr, "paint: UNet loop = full passes %.1f s + DeepCache-cached passes %.1f s + the rest %.1f s\n",
                 part("unet_full"), part("unet_cached"), part("unet_loop") - part("unet_full") - part("unet_cached"));
  if (const auto gpu = diffusion::cuda_peak_allocated_gb())
    std::fprintf(stderr, "paint: peak GPU memory %.2f GB\n", *gpu);
  if (outcome.complete) std::printf("%s\n", (run_dir / "mesh.glb").string().c_str());
}

void run(PaintCliOptions o, const GivenFlags& given, const std::vector<std::string>& command_line) {
  install_interrupt_handler();
  RunPlan plan = plan_run(o, given, command_line, "paint");  // fills o from RUN/run.json on --resume
  std::unique_ptr<DiffusionViewGenerator> generator;
  const GeneratorLoader load = diffusion_generator_loader(generator);
  RunHooks hooks;
  if (!o.quiet)
    hooks.on_models_loaded = [](const ViewGenerator& g) { std::fprintf(stderr, "%s", g.describe().c_str()); };
  const PaintOutcome outcome = run_planned_paint(o, plan, load, hooks);
  print_outcome(outcome, *generator, plan.run.dir, o.quiet);
}

void setup(CLI::App& app) {
  auto options = std::make_shared<PaintCliOptions>();
  auto* cmd = app.add_subcommand("paint", network_command_description("paint"));
  add_paint_options(*cmd, *options);
  cmd->callback([options, cmd] { run(*options, flags_given(*cmd), command_line_of(*cmd)); });
}

TEXTURE_COMMAND("paint", setup);

}  // namespace
}  // namespace texture::cli
