// The models a run paints with, and their records in RUN/run.json (pipeline/run_manifest.h):
// what `texture paint`, `texture edit`, the batch and the library all write before the first
// view. Torch-free: a model is found and fingerprinted from its files (models/model_identity.h);
// nn/ loads it.
#pragma once

#include <string>

#include "core/method_config.h"
#include "pipeline/run_manifest.h"

namespace texture {

struct DiffusionModelPaths {
  std::string depth_model;    // diffusers folder or Hugging Face repo id (resolved offline)
  std::string inpaint_model;  // "" = no inpainting UNet (the first view never needs it)
  // A concept folder from `texture learn` ("" = none): its tokens join the tokenizer and the
  // text encoder, and its fine-tuned UNet replaces the depth UNet (the inpainting UNet stays
  // stock). A prompt with "<D_v>" gets the view's direction token there instead of the
  // ", {direction} view" suffix.
  std::string concept_dir;
  // The tiny autoencoder (--tiny-vae), used when diffusion.vae is "tiny": a folder or repo id;
  // "" = madebyollin/taesd from the Hugging Face cache.
  std::string tiny_vae;
};

// Each model resolved and fingerprinted (models/model_identity.h): the depth model, the
// inpainting model when one is named, the tiny autoencoder (paths.tiny_vae, else the Hugging
// Face repo) only when config.diffusion.vae is "tiny".
void record_models(RunManifest& manifest, const DiffusionModelPaths& paths, const MethodConfig& config);

}  // namespace texture
