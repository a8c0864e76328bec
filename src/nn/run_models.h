// run.json's model records (pipeline/run_manifest.h) for a run painted with `paths`: what
// `texture paint` and the library's paint both write before the first view.
#pragma once

#include "core/method_config.h"
#include "nn/diffusion_generator.h"
#include "pipeline/run_manifest.h"

namespace texture {

// Each model resolved and fingerprinted (models/model_identity.h): the depth model, the
// inpainting model when one is named, the tiny autoencoder (paths.tiny_vae, else the Hugging
// Face repo) only when config.diffusion.vae is "tiny".
void record_models(RunManifest& manifest, const DiffusionModelPaths& paths, const MethodConfig& config);

}  // namespace texture
