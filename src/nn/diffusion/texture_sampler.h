// TEXTure's modified img2img sampling loop (reference: src/stable_diffusion_depth.py
// `StableDiffusion.img2img_step`, TEXTurePaper commit 81e539f; METHOD.md s4.4):
//   * the start latents are pure noise (TEXTure always passes an update mask), the encoded
//     crop is only the blend target `gt_latents`;
//   * before every depth-UNet call (also at i = 0) the kept regions are re-imposed:
//     latents = latents * m + add_noise(gt_latents, noise, t) * (1 - m), with m the checkerboard
//     mask while i < int(len(timesteps) * checkerboard_fraction), else the update mask;
//   * for inpaint_first_iter <= i <= inpaint_last_iter (reference: 10 < i < 20) the inpainting
//     UNet runs instead, on [latents, update mask, masked-image latents] (9 channels), unblended;
//   * decode: (vae.decode(latents / scaling) / 2 + 0.5).clamp(0, 1).
// Every size comes from the inputs (image_size, latent_size), every constant from
// MethodConfig::guide; every random draw can be given (the fixtures) or is drawn from the seed.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <ATen/Tensor.h>

#include "core/method_config.h"
#include "nn/diffusion/schedulers.h"
#include "nn/diffusion/tiny_autoencoder.h"
#include "nn/diffusion/unet.h"
#include "nn/diffusion/vae.h"

namespace texture::diffusion {

struct TextureSamplerModels {
  UNet2DConditionModelImpl* depth_unet = nullptr;    // latent + 1 channels
  UNet2DConditionModelImpl* inpaint_unet = nullptr;  // 2 * latent + 1 channels; needed only with use_inpaint
  AutoencoderKLImpl* vae = nullptr;
  // The tiny autoencoder (TAESD): when set, every encode and decode uses it instead of `vae`
  // (which may then be null); its encoding is deterministic, the posterior draws are unused.
  TinyAutoencoderImpl* tiny_vae = nullptr;
};

struct TextureSamplerInputs {
  at::Tensor text_embeddings;  // [2, seq, C]: cat([uncond(negative prompt), cond])
  at::Tensor image;            // [1, 3, h, w] crop in [0, 1]
  at::Tensor depth;            // [1, 1, h, w] crop depth (0 background, object [0.5, 1])
  // [1, 1, L, L] depth already at the latent size and min-max normalised (paint/depth_prep.h,
  // what the painting pipeline passes); when defined, `depth` is not used.
  at::Tensor depth_latent;
  at::Tensor update_mask;      // [1, 1, h, w] 0/1
  at::Tensor check_mask;       // [1, 1, H, W] 0/1 checkerboard blend mask; undefined = none
  std::int64_t image_size = 0;   // VAE input side (512 for SD2)
  std::int64_t latent_size = 0;  // image_size / VAE factor (64 for SD2)
  // The random draws, each [1, latent channels, latent_size, latent_size]; undefined ones are
  // drawn by draw_missing_noise().
  at::Tensor posterior_noise, masked_posterior_noise, noise, latents_init;

  // The reference reseeds with the run's seed right before `noise` and `latents_init`, so
  // those two are the same for every view; the posterior draws come from the ongoing stream
  // (`posterior_stream`, e.g. seed + view index).
  void draw_missing_noise(std::int64_t latent_channels, std::uint64_t seed, std::uint64_t posterior_stream);
};

struct TextureSamplerOptions {
  double guidance_scale = 7.5;
  std::int64_t num_inference_steps = 50;
  double strength = 1.0;
  bool use_inpaint = false;  // cfg.guide.use_inpainting and paint step > 1
  std::int64_t inpaint_first_iter = 11;
  std::int64_t inpaint_last_iter = 19;
  double check_mask_fraction = 0.5;
  bool blend = true;  // false: ablation "naive" (no re-imposed keep regions)
  // DeepCache (nn/diffusion/deep_cache.h; MethodConfig::diffusion): 1 = every step a full pass.
  int cache_interval = 1;
  int cache_branch = 0;

  // From MethodConfig::guide; `later_view` = paint step > 1 (the first view never inpaints).
  static TextureSamplerOptions from_config(const GuideConfig& guide, bool later_view);
};

struct TextureSamplerTrace {
  std::vector<std::int64_t> timesteps;
  std::vector<std::int64_t> unet;   // 0 depth UNet, 1 inpainting UNet
  std::vector<std::int64_t> blend;  // 1 if the keep regions were blended before the call
  std::vector<std::int64_t> mask;   // 0 none, 1 update mask, 2 check mask
  std::vector<std::int64_t> full_pass;  // 1 a full UNet pass, 0 a cached (DeepCache) one
};

struct TextureSamplerResult {
  at::Tensor latents, decoded, target_rgb;  // float32; target_rgb [1, 3, image_size, image_size]
  TextureSamplerTrace trace;
  // Wall seconds in the VAE (the encodes and the decode) and in the guided loop (the UNet
  // calls, blending and scheduler steps): the split that docs/PERFORMANCE.md reports.
  double vae_seconds = 0, denoise_seconds = 0;
  // Of denoise_seconds: the UNet calls, full and cached passes (DeepCache off: all full).
  double full_unet_seconds = 0, cached_unet_seconds = 0;
  std::int64_t full_unet_passes = 0, cached_unet_passes = 0;
  // depth_latent, update_mask_latent, check_mask_latent, image_pm1, gt_latents,
  // masked_image_pm1, masked_latents, step_latents [K, 1, 4, l, l] (with keep_intermediates).
  std::map<std::string, at::Tensor> intermediates;
};

// `on_step(i, n)` is called after each of the n iterations.
TextureSamplerResult texture_img2img_step(const TextureSamplerModels& models, Scheduler& scheduler,
                                          const TextureSamplerInputs& inputs, const TextureSamplerOptions& options,
                                          const std::function<void(int, int)>& on_step = {},
                                          bool keep_intermediates = false);

}  // namespace texture::diffusion
