// <texture/texture.h>: learning a concept from a textured mesh (texture::texture), the run
// `texture learn MESH -o CONCEPT` makes (nn/training/learn_run.h), with the caller's progress
// and stop callbacks.
#include <texture/texture.h>

#include "core/error.h"
#include "core/file_util.h"
#include "core/method_config.h"
#include "nn/training/learn_run.h"

namespace texture::api {

LearnResult learn(const std::string& textured_mesh, const std::string& concept_dir, const LearnSettings& settings) {
  if (concept_dir.empty()) fail("learn: no concept folder");
  if (settings.seed < 0) fail("learn: the seed must be non-negative");
  if (settings.checkpoint_every < 0) fail("learn: checkpoint_every must be non-negative");
  if (!settings.resume && settings.depth_model.empty()) fail("learn: no depth model");
  MeshLearnRequest request;
  request.mesh = textured_mesh;
  request.load = MeshLoadOptions{settings.mesh.up, true, settings.mesh.allow_external_files};
  request.config = settings.config_file.empty() ? MethodConfig() : load_method_config(settings.config_file);
  if (settings.images_per_direction > 0)
    request.config.transfer.dataset_images_per_direction = settings.images_per_direction;
  if (settings.image_size > 0) request.config.transfer.dataset_image_size = settings.image_size;
  request.steps = settings.steps;
  TrainerOptions& t = request.trainer;
  t.depth_model = settings.depth_model;
  t.concept_dir = concept_dir;
  t.seed = static_cast<std::uint64_t>(settings.seed);
  t.dtype = settings.dtype;
  t.gradient_checkpointing = settings.gradient_checkpointing;
  t.resume = settings.resume;
  t.checkpoint_every = settings.checkpoint_every;
  t.quiet = settings.quiet;
  if (settings.on_progress)
    t.on_step = [&settings](std::int64_t step, std::int64_t steps, float loss) {
      settings.on_progress(LearnProgress{step, steps, loss});
    };
  t.should_stop = settings.should_stop;
  const MeshLearnOutcome outcome = learn_from_mesh(request);
  LearnResult result;
  result.complete = !outcome.report.interrupted;
  result.steps_done = outcome.report.steps_done;
  result.losses = outcome.report.losses;
  result.concept_dir = absolute_path(concept_dir);
  return result;
}

}  // namespace texture::api
