#include "nn/training/learn_run.h"

#include <cstdio>

#include "core/seed_mix.h"
#include "nn/training/learn_report.h"
#include "transfer/dataset.h"

namespace texture {

MeshLearnOutcome learn_from_mesh(const MeshLearnRequest& request) {
  const MethodConfig& config = request.config;
  const std::int64_t steps = request.steps >= 0 ? request.steps : config.transfer.max_train_steps;
  TexturedMesh source = load_textured_mesh(request.mesh, request.load);
  ConceptTrainer trainer(config, request.trainer);

  DatasetOptions d;
  d.images_per_direction = config.transfer.dataset_images_per_direction;
  d.seed = trainer.seed();  // on resume the concept's seed: the same images as before
  d.latent_size = static_cast<int>(config.transfer.dataset_image_size / trainer.vae_downsample_factor());
  const ConceptDataset dataset(std::move(source), config, d);
  const std::uint64_t order_seed = splitmix64(trainer.seed() ^ 0x5eedull);
  // Step k trains on a pseudo-random image of the set, a pure function of (seed, k).
  const ExampleSource examples = [&](std::int64_t k) {
    const int index = static_cast<int>(splitmix64(order_seed + static_cast<std::uint64_t>(k)) %
                                       static_cast<std::uint64_t>(dataset.size()));
    TrainingSample s = dataset.sample(index);
    return TrainExample{std::move(s.image), std::move(s.depth), s.direction_word};
  };
  const bool quiet = request.trainer.quiet;
  if (!quiet) {
    std::fprintf(stderr, "learn: %d images (%d per direction), tokens", dataset.size(), dataset.images_per_direction());
    for (const auto& tok : trainer.tokens()) std::fprintf(stderr, " %s", tok.c_str());
    std::fprintf(stderr, ", from step %lld to %lld, optimizer %s\n", static_cast<long long>(trainer.steps_done()),
                 static_cast<long long>(steps), trainer.optimizer().c_str());
  }
  MeshLearnOutcome outcome;
  outcome.report = trainer.train(examples, steps);
  outcome.images = dataset.size();
  outcome.images_per_direction = dataset.images_per_direction();
  record_training_report(request.trainer.concept_dir, dataset, outcome.report, quiet);  // losses.json, sheet, page
  return outcome;
}

}  // namespace texture
