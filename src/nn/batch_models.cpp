#include "nn/batch_models.h"

namespace texture {

DiffusionViewGenerator& BatchModels::generator_for(const MethodConfig& config, const DiffusionModelPaths& paths) {
  const bool inpaint = needs_inpainting_model(config);
  const std::string key = paths.depth_model + '\n' + (inpaint ? paths.inpaint_model : std::string()) + '\n' +
                          paths.concept_dir + '\n' + config.guide.dtype + '\n' + config.diffusion.vae + '\n' +
                          (config.diffusion.vae == "tiny" ? paths.tiny_vae : std::string());
  if (generator_ && key == key_) {
    generator_->use_config(config);
    return *generator_;
  }
  generator_.reset();  // free the old models before loading the new ones
  generator_ = std::make_unique<DiffusionViewGenerator>(config, paths);
  key_ = key;
  ++loads_;
  return *generator_;
}

}  // namespace texture
