// `texture learn MESH -o CONCEPT_DIR --depth-model DIR`: learn a textured mesh as a concept
// (METHOD.md s5): renders of augmented copies (transfer/dataset.h) train new tokens and the
// depth UNet (nn/training/trainer.h); `texture paint NEW_MESH --concept CONCEPT_DIR` uses it.
// `texture learn --images DIR|IMG... -o CONCEPT_DIR --depth-model DIR`: the same from photos
// (transfer/photo_dataset.h): cut-outs on random colours, depth from a monocular estimator.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>
#include <optional>

#include "cli/mesh_flags.h"
#include "cli/network_commands.h"
#include "cli/registry.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/method_config.h"
#include "cli/photo_inputs.h"
#include "nn/diffusion/concept.h"
#include "nn/diffusion/runtime.h"
#include "nn/training/learn_run.h"
#include "nn/training/trainer.h"
#include "nn/training/learn_report.h"

namespace texture::cli {
namespace {

struct LearnArgs {
  std::string mesh, out, depth_model, config_file, init_word, dtype = "fp32", device = "auto", up = "y";
  std::optional<long long> steps;
  std::optional<std::string> optimizer;
  std::optional<int> images_per_direction, image_size;
  long long seed = 0;
  long long checkpoint_every = 500;
  bool resume = false, gradient_checkpointing = false, quiet = false, allow_external_files = false;
  int threads = 0;
  PhotoArgs photos;             // --images ... (then no MESH)
  std::string depth_estimator;  // "" = the depth model's depth_estimator/
};

// Photos: sample k of the photo data set at step k (its index is the step: every step a fresh
// augmentation, the photos in turn).
void run_photos(const LearnArgs& a, const MethodConfig& config, TrainerOptions t, long long steps) {
  // The photos and their masks first: bad photos fail before seconds of model loading.
  PhotoArgs pa = a.photos;
  pa.dtype = a.dtype, pa.device = a.device, pa.quiet = a.quiet;
  std::vector<Photo> photos = load_photo_set(pa, config);
  bool labelled = false;
  for (const auto& p : photos) labelled = labelled || !p.direction.empty();
  t.view_tokens = labelled;
  std::string base = a.depth_model;
  if (base.empty() && a.resume) base = diffusion::load_concept(a.out).manifest.base_model;
  const std::string estimator = a.depth_estimator.empty() ? base : a.depth_estimator;
  const DepthFunction depth = load_depth_function(estimator, pa);
  ConceptTrainer trainer(config, t);
  PhotoDatasetOptions d;
  d.seed = trainer.seed();  // on --resume the concept's seed: the same samples as before
  d.latent_size = static_cast<int>(config.transfer.dataset_image_size / trainer.vae_downsample_factor());
  const PhotoDataset dataset(std::move(photos), config, d, depth);
  const ExampleSource examples = [&](std::int64_t k) {
    PhotoSample s = dataset.sample(k);
    return TrainExample{std::move(s.image), std::move(s.depth), s.direction};
  };
  if (!a.quiet) {
    std::fprintf(stderr, "learn: %d photos, tokens", dataset.photo_count());
    for (const auto& tok : trainer.tokens()) std::fprintf(stderr, " %s", tok.c_str());
    std::fprintf(stderr, ", from step %lld to %lld, optimizer %s\n", static_cast<long long>(trainer.steps_done()), steps,
                 trainer.optimizer().c_str());
  }
  const TrainReport r = trainer.train(examples, steps);
  record_training_report(a.out, dataset, r, a.quiet);  // losses.json, the photos' sheet, report.html
  if (r.interrupted) {
    std::fprintf(stderr, "learn: interrupted at step %lld; continue with --resume\n",
                 static_cast<long long>(r.steps_done));
    return;
  }
  std::printf("%s\n", a.out.c_str());
}

void run(const LearnArgs& a) {
  install_interrupt_handler();
  diffusion::init_torch_runtime(a.threads);
  MethodConfig config = a.config_file.empty() ? MethodConfig() : load_method_config(a.config_file);
  if (!a.init_word.empty()) config.transfer.init_word = a.init_word;
  if (a.optimizer) config.transfer.optimizer = *a.optimizer;
  if (a.images_per_direction) config.transfer.dataset_images_per_direction = *a.images_per_direction;
  if (a.image_size) config.transfer.dataset_image_size = *a.image_size;
  if (a.seed < 0) fail("--seed must be non-negative");
  if (a.checkpoint_every < 0) fail("--checkpoint-every must be non-negative");
  const long long steps = a.steps ? *a.steps : config.transfer.max_train_steps;
  if (steps < 0) fail("--steps must be non-negative");

  if (a.mesh.empty() == a.photos.images.empty()) fail("texture learn: give either a textured MESH or --images PHOTOS");
  if (a.mesh.empty() && a.images_per_direction)
    fail("--images-per-direction is for a mesh; photos are sampled in turn");
  if (!a.mesh.empty() && (!a.photos.masks_dir.empty() || !a.photos.saliency_model.empty() ||
                          !a.photos.directions.empty() || !a.depth_estimator.empty()))
    fail("--masks, --saliency-model, --direction and --depth-estimator are for --images");
  TrainerOptions t;
  t.depth_model = a.depth_model;
  t.concept_dir = a.out;
  t.seed = static_cast<std::uint64_t>(a.seed);
  t.dtype = a.dtype;
  t.device = a.device;
  t.gradient_checkpointing = a.gradient_checkpointing;
  t.resume = a.resume;
  t.checkpoint_every = a.checkpoint_every;
  t.quiet = a.quiet;
  if (!a.resume && a.depth_model.empty()) fail("--depth-model is required");
  if (a.mesh.empty()) return run_photos(a, config, t, steps);
  MeshLearnRequest request;
  request.mesh = a.mesh;
  request.load = MeshLoadOptions{a.up, true, a.allow_external_files};
  request.config = config;
  request.steps = steps;
  request.trainer = t;
  const TrainReport r = learn_from_mesh(request).report;
  if (r.interrupted) {
    std::fprintf(stderr, "learn: interrupted at step %lld; continue with --resume\n",
                 static_cast<long long>(r.steps_done));
    return;
  }
  std::printf("%s\n", a.out.c_str());
}

void setup(CLI::App& app) {
  auto a = std::make_shared<LearnArgs>();
  auto* cmd = app.add_subcommand("learn", network_command_description("learn"));
  cmd->add_option("mesh", a->mesh, "Textured mesh (OBJ+MTL with map_Kd, or GLB with a base-colour texture)");
  cmd->add_option("--images", a->photos.images,
                  "Photos of an object instead of a mesh: folders (their PNG / JPEG files) or image files");
  cmd->add_option("--masks", a->photos.masks_dir,
                  "Folder with one object mask per photo, matched by file stem (white = object)");
  cmd->add_option("--saliency-model", a->photos.saliency_model,
                  "U2-Net folder (model.safetensors) that finds the object in photos without alpha or mask");
  cmd->add_option("--depth-estimator", a->depth_estimator,
                  "DPT depth estimator for photos: folder or repo id (default: the depth model's depth_estimator/)");
  cmd->add_option("--direction", a->photos.directions,
                  "WORD=PHOTO: label a photo's view (front|left|back|right|overhead|bottom) to learn view tokens too")
      ->take_all();
  cmd->add_option("-o,--output", a->out, "Concept folder to write (and to continue with --resume)")->required();
  cmd->add_option("--depth-model", a->depth_model, "Depth model: diffusers folder or Hugging Face repo id (cache)");
  cmd->add_option("--steps", a->steps, "Total training steps (transfer.max_train_steps; reference 10000)");
  cmd->add_option("--images-per-direction", a->images_per_direction,
                  "Rendered images per direction (transfer.dataset_images_per_direction; reference 256)");
  cmd->add_option("--image-size", a->image_size, "Training image size (transfer.dataset_image_size; 512)");
  cmd->add_option("--init-word", a->init_word, "Word the texture token starts from (transfer.init_word)");
  cmd->add_option("--seed", a->seed, "Seed of the data set and of every training draw")->capture_default_str();
  cmd->add_flag("--resume", a->resume,
                "Continue the training saved in the -o folder (its seed; give the same data-set flags)");
  cmd->add_option("--checkpoint-every", a->checkpoint_every, "Save the concept every N steps (0 = at the end)")
      ->capture_default_str();
  cmd->add_option("--dtype", a->dtype, "Compute dtype: fp32 | bf16 (CPU autocast) | fp16 (CUDA autocast) | auto")
      ->capture_default_str();
  cmd->add_option("--device", a->device, "auto | cpu | cuda")->capture_default_str();
  cmd->add_option("--optimizer", a->optimizer,
                  "transfer.optimizer: auto (adamw8bit on the CPU) | adamw (the reference's, float32 moments) | "
                  "adamw8bit (8-bit block-wise moments, a quarter of the memory); --resume keeps the concept's")
      ->check(CLI::IsMember({"auto", "adamw", "adamw8bit"}));
  cmd->add_flag("--gradient-checkpointing", a->gradient_checkpointing,
                "Recompute UNet block activations in the backward pass (less memory, ~1 more forward)");
  cmd->add_option("--config", a->config_file, "Config file (JSON or YAML) with MethodConfig keys");
  add_allow_external_files(*cmd, a->allow_external_files);
  add_up_axis(*cmd, a->up);
  cmd->add_option("--threads", a->threads, "Intra-op threads (0 = all cores)");
  cmd->add_flag("-q,--quiet", a->quiet, "No progress output");
  cmd->callback([a] { run(*a); });
}

TEXTURE_COMMAND("learn", setup);

}  // namespace
}  // namespace texture::cli
