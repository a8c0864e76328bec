#include "nn/diffusion/depth2img.h"

#include <ATen/ATen.h>
#include <torch/utils.h>

#include "core/error.h"

namespace texture::diffusion {
using models::ClipTokenizer;
using models::TokenizerMode;
namespace {

at::Tensor timestep_tensor(std::int64_t t, const at::Device& device) { return at::full({1}, t, at::TensorOptions(at::kLong).device(device)); }

void require_shape(const at::Tensor& t, std::int64_t dims, const std::string& what) {
  if (!t.defined() || t.dim() != dims) fail(what + ": expected a " + std::to_string(dims) + "-D tensor");
}

}  // namespace

at::Tensor run_guided_loop(Scheduler& scheduler, const std::vector<std::int64_t>& timesteps, at::Tensor latents,
                           const at::Tensor& prompt_embeds, double guidance_scale, const SamplingHooks& hooks) {
  if (!hooks.choose_unet) fail("sampling loop: no UNet chooser");
  if (prompt_embeds.dim() != 3 || prompt_embeds.size(0) != 2)
    fail("sampling loop: prompt embeddings must be [2, seq, C] (unconditional first)");
  latents = latents.to(at::kFloat);
  for (std::size_t k = 0; k < timesteps.size(); ++k) {
    const auto i = static_cast<std::int64_t>(k);
    const std::int64_t t = timesteps[k];
    if (hooks.before_unet) latents = hooks.before_unet(i, t, latents);
    const UNetCall call = hooks.choose_unet(i, t);
    if (!call.unet) fail("sampling loop: no UNet for iteration " + std::to_string(i));
    const auto& params = call.unet->parameters();
    const auto dtype = params.empty() ? at::kFloat : params.front().scalar_type();
    const auto device = params.empty() ? at::Device(at::kCPU) : params.front().device();
    at::Tensor x = scheduler.scale_model_input(at::cat({latents, latents}), t);
    if (call.extra_channels.defined()) x = at::cat({x, call.extra_channels.to(x.scalar_type())}, 1);
    if (x.size(1) != call.unet->config().in_channels)
      fail("sampling loop: the UNet takes " + std::to_string(call.unet->config().in_channels) + " channels, got " +
           std::to_string(x.size(1)));
    const at::Tensor tt = timestep_tensor(t, device);
    const at::Tensor eps =
        (hooks.feature_cache
             ? hooks.feature_cache->forward(*call.unet, x.to(device, dtype), t, tt, prompt_embeds.to(device, dtype))
             : call.unet->forward(x.to(device, dtype), tt, prompt_embeds.to(device, dtype)))
            .to(latents.device(), at::kFloat);
    const auto halves = eps.chunk(2);
    const at::Tensor guided = halves[0] + guidance_scale * (halves[1] - halves[0]);
    latents = scheduler.step(guided, t, latents);
    if (hooks.after_step) hooks.after_step(i, t, eps, guided, latents);
  }
  return latents;
}

at::Tensor encode_prompt_pair(const ClipTokenizer& tokenizer, CLIPTextModelImpl& text_encoder, const std::string& prompt,
                              const std::string& negative_prompt, TokenizerMode mode) {
  const auto max_len = text_encoder.config().max_position_embeddings;
  auto ids_of = [&](const std::string& text) {
    const auto ids = tokenizer.tokenize_padded(text, mode, static_cast<int>(max_len));
    return at::tensor(ids, at::kLong).reshape({1, static_cast<std::int64_t>(ids.size())});
  };
  const auto uncond = text_encoder.forward(ids_of(negative_prompt));
  const auto cond = text_encoder.forward(ids_of(prompt));
  return at::cat({uncond, cond}).to(at::kFloat);
}

at::Tensor encode_image_latents(AutoencoderKLImpl& vae, const at::Tensor& image01, const at::Tensor& posterior_noise,
                                std::map<std::string, at::Tensor>* intermediates) {
  require_shape(image01, 4, "image");
  const auto& p = vae.parameters();
  const auto dtype = p.empty() ? at::kFloat : p.front().scalar_type();
  const auto device = p.empty() ? at::Device(at::kCPU) : p.front().device();
  const at::Tensor x = 2 * image01.to(at::kFloat) - 1;
  const Posterior post = vae.encode(x.to(device, dtype));
  const at::Tensor mean = post.mean.to(at::kCPU, at::kFloat), std = post.std.to(at::kCPU, at::kFloat);
  if (posterior_noise.sizes() != mean.sizes())
    fail("posterior noise has the wrong shape for the VAE's latents of this image");
  const at::Tensor z = mean + std * posterior_noise.to(at::kFloat);
  if (intermediates) {
    (*intermediates)["image_pm1"] = x;
    (*intermediates)["posterior_mean"] = mean;
    (*intermediates)["posterior_std"] = std;
  }
  return vae.scaling_factor() * z;
}

at::Tensor normalize_depth(const at::Tensor& depth, std::int64_t h, std::int64_t w, bool per_sample) {
  require_shape(depth, 4, "depth");
  const at::Tensor d = at::upsample_bicubic2d(depth.to(at::kFloat), {h, w}, /*align_corners=*/false);
  if (per_sample) {
    const auto lo = at::amin(d, {1, 2, 3}, true), hi = at::amax(d, {1, 2, 3}, true);
    return 2.0 * (d - lo) / (hi - lo) - 1.0;
  }
  const auto lo = d.min(), hi = d.max();
  return 2.0 * (d - lo) / (hi - lo) - 1.0;
}

Depth2ImgResult run_depth2img(const Depth2ImgModels& m, Scheduler& scheduler, const Depth2ImgRequest& r,
                              bool keep_intermediates) {
  if (!m.unet || !m.vae || !m.text_encoder || !m.tokenizer) fail("depth2img: a model is missing");
  if (m.unet->config().in_channels != m.vae->config().latent_channels + 1)
    fail("depth2img: the UNet has " + std::to_string(m.unet->config().in_channels) +
         " input channels; a depth UNet takes the latents plus 1 depth channel");
  require_shape(r.image, 4, "depth2img image");
  torch::NoGradGuard no_grad;
  Depth2ImgResult out;
  auto& inter = out.intermediates;

  // 1-2. Prompt embeddings, unconditional first.
  const at::Tensor prompt_embeds = encode_prompt_pair(*m.tokenizer, *m.text_encoder, r.prompt, r.negative_prompt, r.tokenizer_mode);
  // 3. Depth at the latent size, min-max per sample, doubled for guidance.
  const auto f = m.vae->downsample_factor();
  const auto h = r.image.size(2) / f, w = r.image.size(3) / f;
  const at::Tensor depth4 = r.depth_map.dim() == 3 ? r.depth_map.unsqueeze(1) : r.depth_map;
  const at::Tensor depth = normalize_depth(depth4, h, w, /*per_sample=*/true);
  const at::Tensor depth_mask = at::cat({depth, depth});
  // 4. Encode the image.
  const at::Tensor init_latents = encode_image_latents(*m.vae, r.image, r.posterior_noise, keep_intermediates ? &inter : nullptr);
  // 5. Timesteps after strength truncation.
  scheduler.set_timesteps(r.num_inference_steps);
  const auto ts = img2img_timesteps(scheduler, r.strength);
  if (ts.timesteps.empty()) fail("depth2img: strength " + std::to_string(r.strength) + " leaves no denoising step");
  out.timesteps = ts.timesteps;
  // 6. Noise the encoded image to the first timestep.
  const at::Tensor latents_start = scheduler.add_noise(init_latents, r.noise.to(at::kFloat), ts.timesteps.front());
  // 7. The loop.
  std::vector<at::Tensor> unet_out, noise_pred, step_latents;
  SamplingHooks hooks;
  hooks.choose_unet = [&](std::int64_t, std::int64_t) { return UNetCall{m.unet, depth_mask}; };
  if (keep_intermediates)
    hooks.after_step = [&](std::int64_t, std::int64_t, const at::Tensor& raw, const at::Tensor& guided, const at::Tensor& lat) {
      unet_out.push_back(raw);
      noise_pred.push_back(guided);
      step_latents.push_back(lat);
    };
  out.latents = run_guided_loop(scheduler, ts.timesteps, latents_start, prompt_embeds, r.guidance_scale, hooks);
  // 8. Decode (diffusers divides by the scaling factor).
  const auto& p = m.vae->parameters();
  const auto dtype = p.empty() ? at::kFloat : p.front().scalar_type();
  const auto device = p.empty() ? at::Device(at::kCPU) : p.front().device();
  out.decoded = m.vae->decode((out.latents / m.vae->scaling_factor()).to(device, dtype)).to(at::kCPU, at::kFloat);
  out.image_out = (out.decoded / 2 + 0.5).clamp(0, 1);
  if (keep_intermediates) {
    inter["prompt_embeds"] = prompt_embeds;
    inter["depth_mask"] = depth_mask;
    inter["init_latents"] = init_latents;
    inter["latents_start"] = latents_start;
    inter["step_unet_out"] = at::stack(unet_out);
    inter["step_noise_pred"] = at::stack(noise_pred);
    inter["step_latents"] = at::stack(step_latents);
  }
  return out;
}

}  // namespace texture::diffusion
