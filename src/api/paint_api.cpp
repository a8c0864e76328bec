// <texture/texture.h>: painting and editing (texture::texture). A library call is the run the
// CLI makes of the same settings: a PaintRequest with the settings given (pipeline/paint_request.h),
// the same run rules (pipeline/run_plan.h: RUN/run.json, what a resume or an edit takes from a
// run) and the same planned run (pipeline/planned_runs.h), with the caller's progress and stop
// callbacks in place of the CLI's bar and Ctrl-C.
#include <texture/texture.h>

#include <filesystem>
#include <memory>

#include "api/convert.h"
#include "core/error.h"
#include "core/file_util.h"
#include "nn/adam/projection_adam.h"
#include "nn/diffusion_generator.h"
#include "pipeline/planned_runs.h"
#include "pipeline/run_manifest.h"
#include "pipeline/run_plan.h"

namespace texture::api {
namespace {

namespace fs = std::filesystem;

template <typename Settings>
RunHooks hooks_of(const Settings& settings) {
  RunHooks hooks;
  if (settings.on_progress)
    hooks.on_step = [&settings](int view, int views, int step, int steps) {
      settings.on_progress(PaintProgress{view, views, step + 1, steps});  // the sampler counts from 0
    };
  hooks.should_stop = settings.should_stop;
  return hooks;
}

// A resumed run: only the folder is given (every setting comes from its run.json).
PaintRequest resume_request(const std::string& run_dir, const std::string& command, bool quiet) {
  const auto manifest = load_run_manifest(run_dir);
  if (!manifest) fail_file(run_dir, "has no run.json: not a run folder (or one from before run.json)");
  if (manifest->command != command)
    fail_file(run_dir, "is a `texture " + manifest->command + "` run: continue it with resume_" + manifest->command +
                           "() or `texture " + manifest->command + " --resume`");
  PaintRequest o;
  o.resume_dir = run_dir;
  o.quiet = quiet;
  return o;
}

std::vector<std::string> command_line(const char* command, const std::string& mesh, const std::string& run_dir) {
  return {"libtexture", command, absolute_path(mesh), "-o", absolute_path(run_dir)};
}

PaintResult paint_result(const PaintOutcome& outcome, const std::string& run_dir) {
  PaintResult result;
  result.complete = outcome.complete;
  result.views_painted = outcome.views_painted;
  result.run_dir = absolute_path(run_dir);
  if (outcome.complete) {
    result.texture_png = (fs::path(result.run_dir) / "texture.png").string();
    result.mesh_glb = (fs::path(result.run_dir) / "mesh.glb").string();
  }
  return result;
}

PaintResult run_paint(PaintRequest& o, const GivenSettings& given, const std::vector<std::string>& line,
                      const PaintSettings& settings) {
  install_adam_projection();  // projection.solver "adam", as in texture-nn
  RunPlan plan = plan_run(o, given, line, "paint");
  std::unique_ptr<DiffusionViewGenerator> models;  // loaded after the mesh is read
  return paint_result(run_planned_paint(o, plan, diffusion_generator_loader(models), hooks_of(settings)), plan.run.dir);
}

EditResult run_edit(PaintRequest& o, const GivenSettings& given, const std::vector<std::string>& line,
                    EditInputs inputs, const EditSettings& settings) {
  install_adam_projection();
  RunPlan plan = plan_run(o, given, line, "edit", &inputs);
  std::unique_ptr<DiffusionViewGenerator> models;
  const EditOutcome outcome = run_planned_edit(o, plan, inputs, diffusion_generator_loader(models), hooks_of(settings));
  EditResult result;
  result.nothing_to_edit = outcome.scribble_unchanged;
  result.complete = outcome.paint.complete;
  result.views_painted = outcome.paint.views_painted;
  result.run_dir = absolute_path(plan.run.dir);
  result.texture_png = outcome.output;
  if (outcome.tally) {
    result.edited_texels = outcome.tally->edited;
    result.unrefined_texels = outcome.tally->pending;
  }
  return result;
}

void set_views(PaintRequest& o, GivenSettings& given, const std::vector<View>& views) {
  if (views.empty()) return;
  for (const View& v : views) o.view_list.push_back(to_internal(v));
  given.insert("views");
}

}  // namespace

PaintResult paint(const std::string& mesh_path, const std::string& run_dir, const PaintSettings& settings) {
  if (settings.prompt.empty()) fail("paint: the prompt is empty");
  if (run_dir.empty()) fail("paint: no run folder");
  PaintRequest o;
  GivenSettings given = {"mesh", "output", "prompt", "negative-prompt", "seed", "inpaint-model"};
  o.mesh = mesh_path;
  o.run_dir = run_dir;
  o.config_file = settings.config_file;
  o.prompt = settings.prompt;
  o.negative_prompt = settings.negative_prompt;
  o.seed = settings.seed;
  o.depth_model = settings.depth_model;
  o.inpaint_model = settings.inpaint_model;
  o.concept_dir = settings.concept_dir;
  o.quiet = settings.quiet;
  // With a concept the depth model is the concept's base model unless another is named.
  if (settings.concept_dir.empty() || settings.depth_model != PaintRequest().depth_model) given.insert("depth-model");
  if (!settings.config_file.empty()) given.insert("config");
  if (!settings.concept_dir.empty()) given.insert("concept");
  set_views(o, given, settings.views);
  return run_paint(o, given, command_line("paint", mesh_path, run_dir), settings);
}

PaintResult resume_paint(const std::string& run_dir, const PaintSettings& settings) {
  PaintRequest o = resume_request(run_dir, "paint", settings.quiet);
  return run_paint(o, {}, {}, settings);
}

EditResult edit(const std::string& mesh_path, const std::string& run_dir, const EditSettings& settings) {
  if (run_dir.empty()) fail("edit: no run folder");
  PaintRequest o;
  GivenSettings given = {"mesh", "output"};
  o.mesh = mesh_path;
  o.run_dir = run_dir;
  o.quiet = settings.quiet;
  auto give = [&given](const char* name, bool is_given) {
    if (is_given) given.insert(name);
    return is_given;
  };
  if (give("prompt", !settings.prompt.empty())) o.prompt = settings.prompt;
  if (give("negative-prompt", settings.negative_prompt.has_value())) o.negative_prompt = settings.negative_prompt;
  if (give("seed", settings.seed.has_value())) o.seed = settings.seed;
  if (give("config", !settings.config_file.empty())) o.config_file = settings.config_file;
  if (give("depth-model", !settings.depth_model.empty())) o.depth_model = settings.depth_model;
  if (give("inpaint-model", !settings.inpaint_model.empty())) o.inpaint_model = settings.inpaint_model;
  give("texture", !settings.texture.empty());
  give("scribble", !settings.scribble.empty());
  set_views(o, given, settings.views);
  return run_edit(o, given, command_line("edit", mesh_path, run_dir), EditInputs{settings.texture, settings.scribble},
                  settings);
}

EditResult resume_edit(const std::string& run_dir, const EditSettings& settings) {
  PaintRequest o = resume_request(run_dir, "edit", settings.quiet);
  return run_edit(o, {}, {}, EditInputs{}, settings);
}

}  // namespace texture::api
