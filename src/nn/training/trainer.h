// Learning a concept (METHOD.md s5, issue 8): DreamBooth fine-tuning of the depth UNet plus
// textual inversion of new tokens, in libtorch.
//
// New tokens <front> <left> <back> <right> <overhead> <bottom> (initialised from the words'
// embeddings) and the texture token (MethodConfig::transfer.texture_token, from
// transfer.init_word). Each step: one training example (batch 1), the prompt
// "a <D_v> photo of a <S_texture>" with D_v the example's direction token, VAE latents
// (posterior sample x scaling factor, frozen VAE, no grad), noise at a random training
// timestep, UNet input cat(noisy latents, depth), MSE against the scheduler's target (epsilon,
// or v for a v-prediction model). AdamW (transfer.learning_rate / weight_decay) over the UNet
// and the token-embedding table; gradients are clipped to transfer.max_grad_norm; after each
// step every row of the table but the new ones is restored, so only those rows change.
//
// Every random draw of step k comes from a generator seeded with (seed, k) and the example of
// step k is the caller's pure function of k, so a run resumed from a checkpoint computes
// exactly what an uninterrupted run does. Checkpoints are the concept folder itself
// (nn/diffusion/concept.h) plus DIR/training/{optimizer.safetensors or optimizer.pt, state.json}.
//
// Optimizer (transfer.optimizer): torch AdamW (the reference's), or the same update with 8-bit
// block-wise moments (nn/training/adamw8bit.h), the CPU default: a quarter of the state memory.
//
// Precision: float32 master weights always; "bf16" runs the forward under CPU autocast
// (bfloat16 matrix products) with the frozen VAE and text-encoder body stored in bfloat16 (the
// trained token table stays float32), "fp16" (CUDA only) under CUDA autocast with dynamic loss
// scaling. Gradient checkpointing (per UNet block) trades one extra forward for memory.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/method_config.h"
#include "image/image.h"

namespace at {
class Tensor;  // libtorch stays out of headers outside diffusion/; encode_prompt's callers include ATen
}  // namespace at
namespace texture::diffusion {
class CLIPTextModelImpl;
class UNet2DConditionModelImpl;
}  // namespace texture::diffusion

namespace texture {

// One training example: what the data set gives for a step.
struct TrainExample {
  Image image;            // S x S x 3 in [0, 1]; S a multiple of the VAE factor
  Image depth;            // (S / f) x (S / f) x 1 in [-1, 1], prepared as the depth UNet expects
  std::string direction;  // front | left | back | right | overhead | bottom, or "" (an unlabelled
                          // photo): the prompt is then "a photo of a <S_texture>" (the paper's)
};
// The example of training step k (0-based); must be a pure function of k for exact resumes.
using ExampleSource = std::function<TrainExample(std::int64_t step)>;

struct TrainerOptions {
  std::string depth_model;  // diffusers folder or repo id; on --resume "" = the concept's
  std::string concept_dir;  // output (and resume) folder
  std::uint64_t seed = 0;
  std::string dtype = "fp32";   // fp32 | bf16 | fp16 | auto (compute dtype; weights stay fp32)
  std::string device = "auto";  // auto | cpu | cuda
  bool gradient_checkpointing = false;
  // bf16 with the 8-bit optimizer: the UNet's gradients are stored in bfloat16, which is
  // lossless there (trainer.cpp); false keeps float32 (the test that nothing changes).
  bool bf16_gradients = true;
  bool resume = false;  // continue from concept_dir's checkpoint
  // Learn the six view tokens too (a mesh, or photos labelled with --direction); false: only the
  // texture token (unlabelled photos). On resume the concept's tokens are used.
  bool view_tokens = true;
  std::int64_t checkpoint_every = 500;  // steps between checkpoints (0 = only at the end)
  bool quiet = false;
  // For library callers (<texture/texture.h>): told after every step (steps done in total, the
  // total, the step's loss); asked before each step whether to stop, which saves and leaves the
  // training resumable as Ctrl-C does.
  std::function<void(std::int64_t, std::int64_t, float)> on_step;
  std::function<bool()> should_stop;
};

struct TrainReport {
  std::int64_t steps_done = 0;  // in total, including resumed ones
  std::vector<float> losses;    // of the steps this call ran
  bool interrupted = false;
};

class ConceptTrainer {
 public:
  // Loads the depth model (or, with options.resume, the concept and its training state) and
  // adds the tokens. Errors name the files (a model without a depth UNet, a concept from
  // another model, a missing checkpoint, ...).
  ConceptTrainer(const MethodConfig& config, const TrainerOptions& options);
  ~ConceptTrainer();
  ConceptTrainer(const ConceptTrainer&) = delete;
  ConceptTrainer& operator=(const ConceptTrainer&) = delete;

  // Trains until `total_steps` steps are done (counting resumed ones), saving a checkpoint
  // every checkpoint_every steps and at the end; Ctrl-C (core/interrupt.h) stops after the
  // current step and saves. Shows a progress bar with the loss unless quiet.
  TrainReport train(const ExampleSource& source, std::int64_t total_steps);

  // One optimisation step on `example` as step number `step` (draws seeded by it); returns
  // the loss before the update. train() calls this.
  float step(const TrainExample& example, std::int64_t step);
  // The loss of `example` with the draws of step `step`, without any update (evaluation).
  float loss(const TrainExample& example, std::int64_t step);
  // Writes the concept folder with the training state.
  void save();

  std::int64_t steps_done() const;
  std::int64_t vae_downsample_factor() const;  // image side / latent side (8 for SD)
  std::uint64_t seed() const;                  // options.seed, or the resumed concept's seed
  const std::string& optimizer() const;        // adamw | adamw8bit (transfer.optimizer resolved)
  std::int64_t last_gradient_bytes() const;    // the gradients the last step() held (memory)
  std::vector<std::string> tokens() const;     // the learnt token strings, manifest order
  std::int64_t first_new_token_id() const;     // id of tokens()[0]
  // "a <front> photo of a <S_texture>"; "" -> "a photo of a <S_texture>".
  std::string prompt(const std::string& direction) const;
  diffusion::CLIPTextModelImpl& text_encoder();
  diffusion::UNet2DConditionModelImpl& unet();
  // Text-encoder hidden states of `text` (no grad): what painting conditions the UNet on.
  at::Tensor encode_prompt(const std::string& text);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace texture
