#include "pipeline/run_models.h"

#include <string>

#include "models/model_folder.h"
#include "models/model_identity.h"

namespace texture {
namespace {

RecordedModel recorded(const std::string& spec) {
  const models::ModelIdentity m = models::identify_model(spec);
  return {m.spec, m.folder, m.weights_hash};
}

}  // namespace

void record_models(RunManifest& manifest, const DiffusionModelPaths& paths, const MethodConfig& config) {
  manifest.depth_model = recorded(paths.depth_model);
  if (!paths.inpaint_model.empty()) manifest.inpaint_model = recorded(paths.inpaint_model);
  if (config.diffusion.vae == "tiny")
    manifest.tiny_vae = recorded(paths.tiny_vae.empty() ? std::string(models::kTinyAutoencoderRepo) : paths.tiny_vae);
}

}  // namespace texture
