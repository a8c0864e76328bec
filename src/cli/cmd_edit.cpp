// `texture edit MESH --texture ATLAS.png --prompt TEXT -o RUN_DIR [--scribble EDITED.png]`:
// METHOD.md s6. Text refinement starts from the whole texture as refine; scribble editing
// repaints only around the texels the user changed.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "cli/paint_options.h"
#include "cli/network_commands.h"
#include "cli/registry.h"
#include "cli/run_state.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "image/image_io.h"
#include "paint/edit_tally.h"
#include "paint/vertex_colors.h"
#include "nn/diffusion_generator.h"
#include "pipeline/paint_run.h"
#include "pipeline/run_dir.h"
#include "render/texture_sampling.h"

namespace fs = std::filesystem;

namespace texture::cli {
namespace {

struct EditOptions {
  PaintCliOptions paint;
  std::string texture;
  std::string scribble;
};

// How many edited texels the views refined (paint/edit_tally.h), from the final checkpoint;
// exits with kExitNothingEdited when none was.
void report_edit_tally(const std::string& run_dir, const MethodConfig& config) {
  const auto checkpoint = load_checkpoint(run_dir);
  if (!checkpoint) return;
  const EditTally tally = tally_edits(checkpoint->state.meta);
  if (tally.edited > 0 && tally.refined() == 0) {
    std::fprintf(stderr,
                 "edit: nothing was edited: no view sees any of the %zu edited texels at z-normal >= %.2f, so %s "
                 "equals the scribbled texture (add a view that faces the scribble with --views)\n",
                 tally.edited, config.trimap.edit_min_z, (fs::path(run_dir) / "texture.png").string().c_str());
    throw CLI::RuntimeError(kExitNothingEdited);
  }
  if (tally.pending > 0)
    std::fprintf(stderr,
                 "edit: refined %zu of %zu edited texels; %zu are seen by no view at z-normal >= %.2f and stay "
                 "as scribbled\n",
                 tally.refined(), tally.edited, tally.pending, config.trimap.edit_min_z);
}

size_t changed_texels(const Image& a, const Image& b, float threshold) {
  size_t n = 0;
  for (size_t t = 0; t < static_cast<size_t>(a.width) * a.height; ++t) {
    float l1 = 0.f;
    for (int c = 0; c < 3; ++c) l1 += std::fabs(a.data[t * 3 + c] - b.data[t * 3 + c]);
    n += l1 > threshold;
  }
  return n;
}

// `--colors vertex`: text refinement of the mesh's own vertex colours (a PLY or glTF with them,
// e.g. RUN/mesh.ply of `texture paint --colors vertex`); the result is RUN/mesh.ply.
void run_vertex_edit(const EditOptions& e, RunPlan& plan) {
  const PaintCliOptions& o = e.paint;
  if (!e.texture.empty() || !e.scribble.empty())
    fail(
        "edit: --colors vertex refines the mesh's own vertex colours: give no --texture or --scribble "
        "(scribble editing needs an atlas)");
  RunFolder& run = plan.run;
  const PreparedMesh mesh =
      prepare_mesh(o.mesh, MeshLoadOptions{o.up, false, o.allow_external_files}, run.config, UvPolicy::none);
  if (!mesh.mesh.has_colors())
    fail_file(o.mesh,
              "has no vertex colours to refine (a PLY with red / green / blue or a glTF with COLOR_0; "
              "`texture paint --colors vertex` writes one)");
  const Image colors = vertex_color_image(mesh.mesh);
  DiffusionViewGenerator generator(run.config, diffusion_model_paths(o));
  if (!o.quiet) std::fprintf(stderr, "%s", generator.describe().c_str());
  record_run(plan);  // RUN/run.json, before the first view
  PaintJob job = paint_job(o, run);
  job.painter.trimap_mode = TrimapMode::initial_texture;
  job.initial_texture = &colors;
  const PaintOutcome outcome = run_paint_job(mesh, run.config, job, generator);
  if (!o.quiet) std::fprintf(stderr, "edit: %d view(s) in %.1f s\n", outcome.views_painted, outcome.seconds);
  if (outcome.complete) std::printf("%s\n", (fs::path(run.dir) / "mesh.ply").string().c_str());
}

void run(EditOptions e, const GivenFlags& given, const std::vector<std::string>& command_line) {
  install_interrupt_handler();
  PaintCliOptions& o = e.paint;
  EditInputs inputs{e.texture, e.scribble};
  // Fills o and inputs from RUN/run.json on --resume, and the models and config from the run
  // folder of the texture being edited, when it has one.
  RunPlan plan = plan_run(o, given, command_line, "edit", &inputs);
  e.texture = inputs.texture;
  e.scribble = inputs.scribble;
  RunFolder& run = plan.run;
  if (parse_color_target(run.config.projection.target) == ColorTarget::vertex) return run_vertex_edit(e, plan);
  if (e.texture.empty()) fail("edit: --texture is required");
  const Image atlas = load_image_rgb(e.texture);
  require_square_power_of_two(atlas, e.texture);
  Image scribble;
  if (!e.scribble.empty()) {
    scribble = load_image_rgb(e.scribble);
    if (scribble.width != atlas.width || scribble.height != atlas.height)
      fail_file(e.scribble, "is " + std::to_string(scribble.width) + "x" + std::to_string(scribble.height) +
                                " but the texture " + e.texture + " is " + std::to_string(atlas.width) + "x" +
                                std::to_string(atlas.height));
  }
  run.config.atlas.texture_size = atlas.width;  // the atlas defines the texture size
  if (!scribble.empty() && changed_texels(scribble, atlas, run.config.trimap.edit_change_l1) == 0) {
    std::printf("edit: %s does not differ from %s: nothing to edit\n", e.scribble.c_str(), e.texture.c_str());
    throw CLI::RuntimeError(kExitNothingEdited);
  }
  const PreparedMesh mesh =
      prepare_mesh(o.mesh, MeshLoadOptions{o.up, false, o.allow_external_files}, run.config, UvPolicy::require);
  DiffusionViewGenerator generator(run.config, diffusion_model_paths(o));
  if (!o.quiet) {
    if (!plan.source_run.empty())
      std::fprintf(stderr, "edit: models and config of the run in %s\n", plan.source_run.c_str());
    std::fprintf(stderr, "%s", generator.describe().c_str());
  }
  record_run(plan);  // RUN/run.json, before the first view

  PaintJob job = paint_job(o, run);
  job.painter.trimap_mode = scribble.empty() ? TrimapMode::initial_texture : TrimapMode::scribble_edit;
  job.initial_texture = scribble.empty() ? &atlas : &scribble;
  job.reference_texture = scribble.empty() ? nullptr : &atlas;
  const PaintOutcome outcome = run_paint_job(mesh, run.config, job, generator);
  if (!o.quiet) std::fprintf(stderr, "edit: %d view(s) in %.1f s\n", outcome.views_painted, outcome.seconds);
  if (!outcome.complete) return;
  if (!scribble.empty()) report_edit_tally(run.dir, run.config);
  std::printf("%s\n", (fs::path(run.dir) / "texture.png").string().c_str());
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
