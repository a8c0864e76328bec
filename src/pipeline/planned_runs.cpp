#include "pipeline/planned_runs.h"

#include <cmath>
#include <filesystem>

#include "core/error.h"
#include "image/image_io.h"
#include "paint/vertex_colors.h"
#include "pipeline/run_dir.h"
#include "render/texture_sampling.h"

namespace fs = std::filesystem;

namespace texture {
namespace {

MeshLoadOptions load_options(const PaintRequest& o) { return MeshLoadOptions{o.up, false, o.allow_external_files}; }

// The job of the plan with the caller's hooks, the models loaded and RUN/run.json written.
PaintOutcome paint_prepared(const PaintRequest& o, RunPlan& plan, const PreparedMesh& mesh, const GeneratorLoader& load,
                            const RunHooks& hooks, PaintJob job) {
  ViewGenerator& generator = load(plan.run.config, diffusion_model_paths(o));
  if (hooks.on_models_loaded) hooks.on_models_loaded(generator);
  record_run(plan);  // RUN/run.json, before the first view
  job.on_step = hooks.on_step;
  job.should_stop = hooks.should_stop;
  return run_paint_job(mesh, plan.run.config, job, generator);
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

// Refines the mesh's own vertex colours (a PLY or glTF with them, e.g. RUN/mesh.ply of
// `texture paint --colors vertex`); the result is RUN/mesh.ply.
EditOutcome edit_vertex_colors(const PaintRequest& o, RunPlan& plan, const EditInputs& inputs,
                               const GeneratorLoader& load, const RunHooks& hooks) {
  if (!inputs.texture.empty() || !inputs.scribble.empty())
    fail(
        "edit: --colors vertex refines the mesh's own vertex colours: give no --texture or --scribble "
        "(scribble editing needs an atlas)");
  const PreparedMesh mesh = prepare_mesh(o.mesh, load_options(o), plan.run.config, UvPolicy::none);
  if (!mesh.mesh.has_colors())
    fail_file(o.mesh,
              "has no vertex colours to refine (a PLY with red / green / blue or a glTF with COLOR_0; "
              "`texture paint --colors vertex` writes one)");
  const Image colors = vertex_color_image(mesh.mesh);
  PaintJob job = paint_job(o, plan.run);
  job.painter.trimap_mode = TrimapMode::initial_texture;
  job.initial_texture = &colors;
  EditOutcome e;
  e.paint = paint_prepared(o, plan, mesh, load, hooks, job);
  if (e.paint.complete) e.output = (fs::path(plan.run.dir) / "mesh.ply").string();
  return e;
}

}  // namespace

PaintOutcome run_planned_paint(const PaintRequest& o, RunPlan& plan, const GeneratorLoader& load,
                               const RunHooks& hooks) {
  const PreparedMesh mesh =
      prepare_mesh(o.mesh, load_options(o), plan.run.config, paint_uv_policy(plan.run.config, o.unwrap));
  return paint_prepared(o, plan, mesh, load, hooks, paint_job(o, plan.run));
}

EditOutcome run_planned_edit(const PaintRequest& o, RunPlan& plan, const EditInputs& inputs,
                             const GeneratorLoader& load, const RunHooks& hooks) {
  RunFolder& run = plan.run;
  if (parse_color_target(run.config.projection.target) == ColorTarget::vertex)
    return edit_vertex_colors(o, plan, inputs, load, hooks);
  if (inputs.texture.empty()) fail("edit: --texture is required");
  const Image atlas = load_image_rgb(inputs.texture);
  require_square_power_of_two(atlas, inputs.texture);
  Image scribble;
  if (!inputs.scribble.empty()) {
    scribble = load_image_rgb(inputs.scribble);
    if (scribble.width != atlas.width || scribble.height != atlas.height)
      fail_file(inputs.scribble, "is " + std::to_string(scribble.width) + "x" + std::to_string(scribble.height) +
                                     " but the texture " + inputs.texture + " is " + std::to_string(atlas.width) + "x" +
                                     std::to_string(atlas.height));
  }
  run.config.atlas.texture_size = atlas.width;  // the atlas defines the texture size
  EditOutcome e;
  if (!scribble.empty() && changed_texels(scribble, atlas, run.config.trimap.edit_change_l1) == 0) {
    e.scribble_unchanged = true;
    return e;
  }
  const PreparedMesh mesh = prepare_mesh(o.mesh, load_options(o), run.config, UvPolicy::require);
  PaintJob job = paint_job(o, run);
  job.painter.trimap_mode = scribble.empty() ? TrimapMode::initial_texture : TrimapMode::scribble_edit;
  job.initial_texture = scribble.empty() ? &atlas : &scribble;
  job.reference_texture = scribble.empty() ? nullptr : &atlas;
  e.paint = paint_prepared(o, plan, mesh, load, hooks, job);
  if (!e.paint.complete) return e;
  e.output = (fs::path(run.dir) / "texture.png").string();
  if (!scribble.empty())
    if (const auto checkpoint = load_checkpoint(run.dir)) e.tally = tally_edits(checkpoint->state.meta);
  return e;
}

}  // namespace texture
