// Finding a Stable Diffusion model on disk: a diffusers folder (model_index.json with unet/,
// vae/, text_encoder/, tokenizer/, scheduler/) given as a path, or a Hugging Face repo id such
// as "stabilityai/stable-diffusion-2-depth" resolved offline in the Hugging Face cache
// ($HF_HUB_CACHE, else $HF_HOME/hub, else $XDG_CACHE_HOME/huggingface/hub, else
// ~/.cache/huggingface/hub; models--ORG--NAME/snapshots/REV with REV from refs/main).
// No libtorch here: this only checks files, so every wrong folder fails before any loading.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace texture::models {

// The tiny autoencoder TAESD (diffusers AutoencoderTiny layout: config.json and weights at the
// repository's root), looked up like the pipelines when diffusion.vae is "tiny".
inline constexpr const char* kTinyAutoencoderRepo = "madebyollin/taesd";

// The Hugging Face hub cache folder (it need not exist).
std::string hf_hub_cache_dir();

// `spec` is an existing folder (returned as is), or ORG/NAME[@REVISION] looked up in the hub
// cache (REVISION: a branch or tag under refs/, or a snapshot hash; default main). Error with
// the paths tried when neither exists.
std::string resolve_model_location(const std::string& spec);

struct ModelFolder {
  std::string root;          // the diffusers folder
  nlohmann::json index;      // model_index.json
  std::string pipeline;      // its _class_name, e.g. StableDiffusionDepth2ImgPipeline
  std::string unet, vae, text_encoder, tokenizer, scheduler;  // component folders

  // Resolves `spec`, reads model_index.json and checks each component the pipeline needs
  // (config.json / scheduler_config.json / vocab.json + merges.txt, and a .safetensors
  // weights file, possibly *.fp16.safetensors). `expected_pipeline` ("" = any) is compared
  // with the index's _class_name: "DIR/model_index.json: is a StableDiffusionPipeline, expected
  // StableDiffusionDepth2ImgPipeline".
  // `unet_in_channels` (0 = any): 5 for a depth model, 9 for an inpainting model; another
  // count in unet/config.json is an Error naming that file.
  static ModelFolder open(const std::string& spec, const std::string& expected_pipeline = "",
                          int unet_in_channels = 0);
};

}  // namespace texture::models
