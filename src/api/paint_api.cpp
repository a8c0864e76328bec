// <texture/texture.h>: painting (texture::texture), the run `texture paint` makes: the same
// config resolution for the settings a library caller gives, RUN/run.json before the first view,
// and the pipeline's run_paint_job with the caller's progress and stop callbacks.
#include <texture/texture.h>

#include <filesystem>

#include "api/convert.h"
#include "core/content_hash.h"
#include "core/error.h"
#include "core/file_util.h"
#include "core/method_config.h"
#include "models/model_identity.h"
#include "paint_adam/projection_adam.h"
#include "nn/diffusion_generator.h"
#include "nn/run_models.h"
#include "pipeline/paint_run.h"
#include "pipeline/run_manifest.h"

namespace texture::api {
namespace {

namespace fs = std::filesystem;

// Where a recorded model is now (its folder, or its repo id in this machine's cache).
std::string located(const RecordedModel& recorded, const char* what) {
  const auto found = models::locate_recorded_model({recorded.spec, recorded.folder, recorded.weights_hash});
  if (!found) fail("resume: the run's " + std::string(what) + " (" + recorded.spec + ") is not on this machine");
  return found->folder;
}

PaintResult run(const RunManifest& manifest, const std::string& run_dir, bool resume, const PaintSettings& settings) {
  install_adam_projection();  // projection.solver "adam", as in texture-nn
  const MethodConfig& config = manifest.config;
  MeshLoadOptions load;
  load.up = manifest.options.up;
  load.load_textures = false;
  load.allow_external_files = manifest.options.allow_external_files;
  const PreparedMesh mesh = prepare_mesh(manifest.mesh, load, config, paint_uv_policy(config, manifest.options.unwrap));
  DiffusionModelPaths paths;
  paths.depth_model = resume ? located(manifest.depth_model, "depth model") : manifest.depth_model.folder;
  paths.inpaint_model = manifest.inpaint_model.spec.empty() ? ""
                        : resume                            ? located(manifest.inpaint_model, "inpainting model")
                                                            : manifest.inpaint_model.folder;
  paths.concept_dir = manifest.concept_dir;
  if (config.diffusion.vae == "tiny")
    paths.tiny_vae = resume ? located(manifest.tiny_vae, "tiny autoencoder") : manifest.tiny_vae.folder;
  DiffusionViewGenerator generator(config, paths);
  if (!resume) save_run_manifest(run_dir, manifest);  // before the first view, as `texture paint`

  PaintJob job;
  job.run_dir = run_dir;
  job.resume = resume;
  job.mode = parse_paint_mode(config.guide.mode);
  job.turntable_frames = manifest.options.turntable_frames;
  job.save_view_images = manifest.options.save_view_images;
  job.quiet = settings.quiet;
  if (settings.on_progress)
    job.on_step = [&settings](int view, int views, int step, int steps) {
      settings.on_progress(PaintProgress{view, views, step + 1, steps});  // the sampler counts from 0
    };
  job.should_stop = settings.should_stop;
  const PaintOutcome outcome = run_paint_job(mesh, config, job, generator);

  PaintResult result;
  result.complete = outcome.complete;
  result.views_painted = outcome.views_painted;
  result.run_dir = run_dir;
  if (outcome.complete) {
    result.texture_png = (fs::path(run_dir) / "texture.png").string();
    result.mesh_glb = (fs::path(run_dir) / "mesh.glb").string();
  }
  return result;
}

}  // namespace

PaintResult paint(const std::string& mesh_path, const std::string& run_dir, const PaintSettings& settings) {
  if (settings.prompt.empty()) fail("paint: the prompt is empty");
  if (run_dir.empty()) fail("paint: no run folder");
  MethodConfig config = settings.config_file.empty() ? MethodConfig{} : load_method_config(settings.config_file);
  config.guide.prompt = settings.prompt;
  config.guide.negative_prompt = settings.negative_prompt;
  config.guide.seed = settings.seed;
  if (!settings.views.empty()) {
    config.camera.views.clear();
    for (const View& v : settings.views) config.camera.views.push_back(to_internal(v));
  }
  if (fs::exists(run_manifest_path(run_dir)))
    fail_file(run_dir, "already holds a run (resume_paint() continues it; or give another folder)");

  RunManifest m;
  m.command = "paint";
  m.command_line = {"libtexture", "paint", absolute_path(mesh_path), "-o", absolute_path(run_dir)};
  m.mesh = absolute_path(mesh_path);
  m.mesh_hash = file_content_hash(mesh_path);
  DiffusionModelPaths paths;
  paths.depth_model = settings.depth_model;
  paths.inpaint_model = settings.inpaint_model;
  record_models(m, paths, config);
  m.config = config;
  return run(m, absolute_path(run_dir), false, settings);
}

PaintResult resume_paint(const std::string& run_dir, const PaintSettings& settings) {
  const auto manifest = load_run_manifest(run_dir);
  if (!manifest) fail_file(run_dir, "has no run.json: not a run folder (or one from before run.json)");
  if (manifest->command != "paint") fail_file(run_dir, "is an edit run: continue it with `texture edit --resume`");
  if (file_content_hash(manifest->mesh) != manifest->mesh_hash)
    fail_file(manifest->mesh, "changed since the run started (its hash differs from RUN/run.json's)");
  return run(*manifest, absolute_path(run_dir), true, settings);
}

}  // namespace texture::api
