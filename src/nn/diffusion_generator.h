// The diffusion half of a painting view (METHOD.md s4.4) on Stable Diffusion 2: loads the
// depth model (UNet, VAE, text encoder, tokenizer, scheduler) and the inpainting UNet once,
// encodes "{prompt}, {direction} view" once per direction, and runs TEXTure's sampling loop
// (nn/diffusion/texture_sampler.h) per view. libtorch stays behind the pimpl.
#pragma once

#include <map>
#include <memory>
#include <string>

#include "core/method_config.h"
#include "pipeline/painter.h"
#include "pipeline/planned_runs.h"
#include "pipeline/run_models.h"

namespace texture {

// The config needs the inpainting UNet (a mode that inpaints, with more than one view).
bool needs_inpainting_model(const MethodConfig& config);

class DiffusionViewGenerator : public ViewGenerator {
 public:
  DiffusionViewGenerator(const MethodConfig& config, const DiffusionModelPaths& paths);
  ~DiffusionViewGenerator() override;
  Image generate(const ViewDiffusionInput& input, const std::function<void(int, int)>& on_step) override;

  // Paints the next run with these models and `config` (another prompt, seed, schedule,
  // sizes): `texture batch` loads the models once. The dtype must be the one loaded, and the
  // inpainting UNet loaded when `config` needs it. Text embeddings stay cached by prompt; the
  // time split starts again from zero.
  void use_config(const MethodConfig& config);

  // One line per loaded model: path, parameters, size, dtype.
  std::string describe() const override;
  // Wall seconds so far by part: "load", "text_encoder", "unet_loop" (the UNet calls with
  // blending and scheduler steps), "vae" (encodes + decodes), "sampling_other" (crop
  // tensors, depth preparation, noise draws); of unet_loop, "unet_full" and "unet_cached" (the
  // full and the DeepCache-cached UNet passes).
  std::map<std::string, double> seconds_by_part() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The loader a planned run (pipeline/planned_runs.h) asks for its models with: it loads them
// into `slot`, which keeps them (for the caller's summary of the run) until it is reset.
GeneratorLoader diffusion_generator_loader(std::unique_ptr<DiffusionViewGenerator>& slot);

}  // namespace texture
