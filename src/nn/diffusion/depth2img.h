// The depth-conditioned img2img sampling loop of diffusers' StableDiffusionDepth2ImgPipeline
// (0.25), step for step as tests/fixtures/reference/README.md "pipeline_depth2img" lists it, built
// on a generic classifier-free-guidance loop whose hooks the painting pipeline uses: a
// per-step callback that may replace the latents (TEXTure's blending) and a per-step choice
// of UNet and conditioning channels (depth or inpainting).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <ATen/Tensor.h>

#include "nn/diffusion/clip_text.h"
#include "nn/diffusion/deep_cache.h"
#include "nn/diffusion/schedulers.h"
#include "models/tokenizer.h"
#include "nn/diffusion/unet.h"
#include "nn/diffusion/vae.h"

namespace texture::diffusion {

// ---- the generic loop -------------------------------------------------------------------

// What one iteration's network call is: the UNet and the channels concatenated after the
// (doubled, scaled) latents, already doubled for the two guidance halves ([2, k, h, w]).
struct UNetCall {
  UNet2DConditionModelImpl* unet = nullptr;
  at::Tensor extra_channels;
};

struct SamplingHooks {
  // Before iteration i's network call: returns the latents to denoise (e.g. blended with the
  // noised known image). Unset = unchanged.
  std::function<at::Tensor(std::int64_t i, std::int64_t t, const at::Tensor& latents)> before_unet;
  // Iteration i's network. Required.
  std::function<UNetCall(std::int64_t i, std::int64_t t)> choose_unet;
  // After the scheduler step (latents_after) with the raw [2, ...] and guided predictions;
  // for progress, traces and the fixtures' per-step intermediates. Optional.
  std::function<void(std::int64_t i, std::int64_t t, const at::Tensor& unet_out, const at::Tensor& guided,
                     const at::Tensor& latents_after)>
      after_step;
  // DeepCache (nn/diffusion/deep_cache.h): when set, each network call goes through it. Optional.
  FeatureCache* feature_cache = nullptr;
};

// For each t of `timesteps` (i = 0, 1, ...): latents = before_unet(i, t, latents);
// x = scale_model_input(cat([latents, latents])); eps = unet(cat([x, extra]), t, prompt_embeds);
// eps = eps_u + g (eps_c - eps_u); latents = scheduler.step(eps, t, latents). Latents, the
// guidance and the scheduler stay float32; the UNet runs in its own dtype. prompt_embeds is
// [2, seq, C] with the unconditional half first.
at::Tensor run_guided_loop(Scheduler& scheduler, const std::vector<std::int64_t>& timesteps, at::Tensor latents,
                           const at::Tensor& prompt_embeds, double guidance_scale, const SamplingHooks& hooks);

// ---- pieces both pipelines share --------------------------------------------------------

// cat([text_encoder(ids(negative)), text_encoder(ids(prompt))]) -> [2, 77, C] float32 (the
// tokenizer's padded ids, in `mode`).
at::Tensor encode_prompt_pair(const models::ClipTokenizer& tokenizer, CLIPTextModelImpl& text_encoder, const std::string& prompt,
                              const std::string& negative_prompt, models::TokenizerMode mode = models::TokenizerMode::HfSd2);

// vae.encode(2 * image - 1) -> scaling_factor * (mean + std * posterior_noise), float32.
at::Tensor encode_image_latents(AutoencoderKLImpl& vae, const at::Tensor& image01, const at::Tensor& posterior_noise,
                                std::map<std::string, at::Tensor>* intermediates = nullptr);

// Bicubic (align_corners false) to h x w, then 2 (d - min) / (max - min) - 1. per_sample:
// min / max per batch row (diffusers); otherwise over the whole tensor (TEXTure).
at::Tensor normalize_depth(const at::Tensor& depth, std::int64_t h, std::int64_t w, bool per_sample);

// ---- StableDiffusionDepth2ImgPipeline ---------------------------------------------------

struct Depth2ImgModels {
  UNet2DConditionModelImpl* unet = nullptr;  // in_channels = latent + 1
  AutoencoderKLImpl* vae = nullptr;
  CLIPTextModelImpl* text_encoder = nullptr;
  const models::ClipTokenizer* tokenizer = nullptr;
};

struct Depth2ImgRequest {
  std::string prompt, negative_prompt;
  at::Tensor image;            // [1, 3, H, W] in [0, 1]
  at::Tensor depth_map;        // [1, h, w] or [1, 1, h, w], any range
  at::Tensor posterior_noise;  // [1, 4, H/f, W/f]: the VAE posterior draw
  at::Tensor noise;            // [1, 4, H/f, W/f]: add_noise's draw
  double strength = 0.8;
  std::int64_t num_inference_steps = 50;
  double guidance_scale = 7.5;
  models::TokenizerMode tokenizer_mode = models::TokenizerMode::HfSd2;
};

struct Depth2ImgResult {
  at::Tensor latents, decoded, image_out;  // float32
  std::vector<std::int64_t> timesteps;     // those denoised
  std::map<std::string, at::Tensor> intermediates;  // the fixture's intermediate.* names
};

// `scheduler` must be fresh or reset; set_timesteps is called here.
Depth2ImgResult run_depth2img(const Depth2ImgModels& models, Scheduler& scheduler, const Depth2ImgRequest& request,
                              bool keep_intermediates = false);

}  // namespace texture::diffusion
