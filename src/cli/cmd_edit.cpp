// `texture edit MESH --texture ATLAS.png --prompt TEXT -o RUN_DIR [--scribble EDITED.png]`:
// METHOD.md s6. Text refinement starts from the whole texture as refine; scribble editing
// repaints only around the texels the user changed.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>

#include "cli/paint_options.h"
#include "cli/network_commands.h"
#include "cli/registry.h"
#include "cli/run_state.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "nn/diffusion_generator.h"
#include "paint/edit_tally.h"
#include "pipeline/planned_runs.h"

namespace texture::cli {
namespace {

struct EditOptions {
  PaintCliOptions paint;
  std::string texture;
  std::string scribble;
};

// How many edited texels the views refined (paint/edit_tally.h); exits with
// kExitNothingEdited when none was.
void report_edit_tally(const EditTally& tally, const std::string& texture_png, const MethodConfig& config) {
  if (tally.edited > 0 && tally.refined() == 0) {
    std::fprintf(stderr,
                 "edit: nothing was edited: no view sees any of the %zu edited texels at z-normal >= %.2f, so %s "
                 "equals the scribbled texture (add a view that faces the scribble with --views)\n",
                 tally.edited, config.trimap.edit_min_z, texture_png.c_str());
    throw CLI::RuntimeError(kExitNothingEdited);
  }
  if (tally.pending > 0)
    std::fprintf(stderr,
                 "edit: refined %zu of %zu edited texels; %zu are seen by no view at z-normal >= %.2f and stay "
                 "as scribbled\n",
                 tally.refined(), tally.edited, tally.pending, config.trimap.edit_min_z);
}

void run(EditOptions e, const GivenFlags& given, const std::vector<std::string>& command_line) {
  install_interrupt_handler();
  PaintCliOptions& o = e.paint;
  EditInputs inputs{e.texture, e.scribble};
  // Fills o and inputs from RUN/run.json on --resume, and the models and config from the run
  // folder of the texture being edited, when it has one.
  RunPlan plan = plan_run(o, given, command_line, "edit", &inputs);
  std::unique_ptr<DiffusionViewGenerator> generator;
  const GeneratorLoader load = diffusion_generator_loader(generator);
  RunHooks hooks;
  if (!o.quiet)
    hooks.on_models_loaded = [&plan](const ViewGenerator& g) {
      if (!plan.source_run.empty())
        std::fprintf(stderr, "edit: models and config of the run in %s\n", plan.source_run.c_str());
      std::fprintf(stderr, "%s", g.describe().c_str());
    };
  const EditOutcome outcome = run_planned_edit(o, plan, inputs, load, hooks);
  if (outcome.scribble_unchanged) {
    std::printf("edit: %s does not differ from %s: nothing to edit\n", inputs.scribble.c_str(), inputs.texture.c_str());
    throw CLI::RuntimeError(kExitNothingEdited);
  }
  if (!o.quiet)
    std::fprintf(stderr, "edit: %d view(s) in %.1f s\n", outcome.paint.views_painted, outcome.paint.seconds);
  if (!outcome.paint.complete) return;
  if (outcome.tally) report_edit_tally(*outcome.tally, outcome.output, plan.run.config);
  std::printf("%s\n", outcome.output.c_str());
}

void setup(CLI::App& app) {
  auto e = std::make_shared<EditOptions>();
  auto* cmd = app.add_subcommand("edit", network_command_description("edit"));
  add_paint_options(*cmd, e->paint);
  cmd->add_option("--texture", e->texture, "The mesh's current texture atlas (PNG/JPEG); optional with --resume");
  cmd->add_option("--scribble", e->scribble, "The same atlas with the user's scribbles (scribble editing)");
  cmd->callback([e, cmd] { run(*e, flags_given(*cmd), command_line_of(*cmd)); });
}

TEXTURE_COMMAND("edit", setup);

}  // namespace
}  // namespace texture::cli
