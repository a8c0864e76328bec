#include "nn/diffusion/texture_sampler.h"

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <torch/utils.h>

#include "core/error.h"
#include "core/stopwatch.h"
#include "nn/diffusion/depth2img.h"

namespace texture::diffusion {
namespace {

void require_4d(const at::Tensor& t, std::int64_t channels, const std::string& what) {
  if (!t.defined() || t.dim() != 4 || t.size(0) != 1 || (channels > 0 && t.size(1) != channels))
    fail("texture sampler: " + what + " must be [1, " + (channels > 0 ? std::to_string(channels) : "C") +
         ", h, w]");
}

// F.interpolate(x, (n, n)) with the default (legacy) nearest rule.
at::Tensor nearest(const at::Tensor& x, std::int64_t n) { return at::upsample_nearest2d(x.to(at::kFloat), {n, n}); }

}  // namespace

void TextureSamplerInputs::draw_missing_noise(std::int64_t c, std::uint64_t seed, std::uint64_t posterior_stream) {
  const std::vector<std::int64_t> shape = {1, c, latent_size, latent_size};
  auto post = at::make_generator<at::CPUGeneratorImpl>(posterior_stream);
  if (!posterior_noise.defined()) posterior_noise = at::randn(shape, post, at::kFloat);
  if (!masked_posterior_noise.defined()) masked_posterior_noise = at::randn(shape, post, at::kFloat);
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  if (!noise.defined()) noise = at::randn(shape, gen, at::kFloat);
  if (!latents_init.defined()) latents_init = at::randn(shape, gen, at::kFloat);
}

TextureSamplerOptions TextureSamplerOptions::from_config(const GuideConfig& g, bool later_view) {
  TextureSamplerOptions o;
  o.guidance_scale = static_cast<double>(g.guidance_scale);
  o.num_inference_steps = g.num_inference_steps;
  o.strength = strength_from_float(g.strength);
  o.use_inpaint = g.use_inpainting && later_view;
  o.inpaint_first_iter = g.inpaint_first_iter;
  o.inpaint_last_iter = g.inpaint_last_iter;
  o.check_mask_fraction = strength_from_float(g.checkerboard_fraction);
  o.blend = g.mode != "naive";
  // cache_interval / cache_branch come from MethodConfig::diffusion (set by the caller).
  if (g.mode == "naive" || g.mode == "keep") o.use_inpaint = false;
  return o;
}

TextureSamplerResult texture_img2img_step(const TextureSamplerModels& m, Scheduler& scheduler,
                                          const TextureSamplerInputs& in, const TextureSamplerOptions& o,
                                          const std::function<void(int, int)>& on_step, bool keep_intermediates) {
  if (!m.depth_unet || (!m.vae && !m.tiny_vae)) fail("texture sampler: the depth UNet and a VAE are required");
  if (o.use_inpaint && !m.inpaint_unet) fail("texture sampler: inpainting iterations need the inpainting UNet");
  const auto lc = m.tiny_vae ? m.tiny_vae->config().latent_channels : m.vae->config().latent_channels;
  const auto vae_factor = m.tiny_vae ? m.tiny_vae->downsample_factor() : m.vae->downsample_factor();
  if (m.depth_unet->config().in_channels != lc + 1)
    fail("texture sampler: the depth UNet takes " + std::to_string(m.depth_unet->config().in_channels) +
         " channels, expected " + std::to_string(lc + 1) + " (latents + depth)");
  if (o.use_inpaint && m.inpaint_unet->config().in_channels != 2 * lc + 1)
    fail("texture sampler: the inpainting UNet takes " + std::to_string(m.inpaint_unet->config().in_channels) +
         " channels, expected " + std::to_string(2 * lc + 1));
  const auto L = in.latent_size, S = in.image_size;
  if (L <= 0 || S <= 0 || S != L * vae_factor)
    fail("texture sampler: image size " + std::to_string(S) + " must be latent size " + std::to_string(L) +
         " times the VAE factor " + std::to_string(vae_factor));
  require_4d(in.image, 3, "image");
  if (in.depth_latent.defined()) {
    if (in.depth_latent.dim() != 4 || in.depth_latent.size(0) != 1 || in.depth_latent.size(1) != 1 ||
        in.depth_latent.size(2) != in.latent_size || in.depth_latent.size(3) != in.latent_size)
      fail("texture sampler: the prepared depth must be [1, 1, latent_size, latent_size]");
  } else {
    require_4d(in.depth, 1, "depth");
  }
  require_4d(in.update_mask, 1, "update mask");
  if (in.check_mask.defined()) require_4d(in.check_mask, 1, "check mask");
  for (const auto* t : {&in.posterior_noise, &in.noise, &in.latents_init})
    if (!t->defined() || t->sizes() != at::IntArrayRef({1, lc, L, L}))
      fail("texture sampler: a random draw is missing or not [1, " + std::to_string(lc) + ", L, L]");
  if (o.use_inpaint && (!in.masked_posterior_noise.defined() || in.masked_posterior_noise.sizes() != in.noise.sizes()))
    fail("texture sampler: the masked-image posterior draw is missing");

  torch::NoGradGuard no_grad;
  TextureSamplerResult out;
  auto& inter = out.intermediates;

  // Depth: bicubic to the latent size, one global min-max (TEXTure), doubled for guidance.
  const at::Tensor depth =
      in.depth_latent.defined() ? in.depth_latent.to(at::kFloat) : normalize_depth(in.depth, L, L, /*per_sample=*/false);
  const at::Tensor depth2 = at::cat({depth, depth});
  // The crop at the VAE size, encoded with the given posterior draw: the blend target.
  const at::Tensor image_s = at::upsample_bilinear2d(in.image.to(at::kFloat), {S, S}, /*align_corners=*/false);
  std::map<std::string, at::Tensor> enc;
  auto encode = [&](const at::Tensor& image01, const at::Tensor& posterior_noise,
                    std::map<std::string, at::Tensor>* record) {
    return m.tiny_vae ? encode_tiny_latents(*m.tiny_vae, image01, record)
                      : encode_image_latents(*m.vae, image01, posterior_noise, record);
  };
  auto vae_start = SteadyClock::now();
  const at::Tensor gt_latents = encode(image_s, in.posterior_noise, &enc);
  at::Tensor masked_latents;
  if (o.use_inpaint) {
    const at::Tensor mask_s = nearest(in.update_mask, S);
    const at::Tensor masked = image_s * (mask_s < 0.5) + 0.5 * (mask_s >= 0.5);
    std::map<std::string, at::Tensor> menc;
    masked_latents = encode(masked, in.masked_posterior_noise, &menc);
    if (keep_intermediates) {
      inter["masked_image_pm1"] = menc["image_pm1"];
      inter["masked_latents"] = masked_latents;
    }
  }
  out.vae_seconds += seconds_since(vae_start);
  const at::Tensor update_l = nearest(in.update_mask, L);
  const at::Tensor check_l = in.check_mask.defined() ? nearest(in.check_mask, L) : at::Tensor();
  const at::Tensor inpaint_extra =
      o.use_inpaint ? at::cat({at::cat({update_l, update_l}), at::cat({masked_latents, masked_latents})}, 1) : at::Tensor();

  scheduler.set_timesteps(o.num_inference_steps);
  const auto ts = img2img_timesteps(scheduler, o.strength).timesteps;
  if (ts.empty()) fail("texture sampler: strength leaves no denoising step");
  const auto n = static_cast<std::int64_t>(ts.size());
  const auto check_iters = static_cast<std::int64_t>(static_cast<double>(n) * o.check_mask_fraction);
  const at::Tensor noise = in.noise.to(at::kFloat);

  auto is_inpaint_iter = [&](std::int64_t i) {
    return o.use_inpaint && i >= o.inpaint_first_iter && i <= o.inpaint_last_iter;
  };
  std::vector<at::Tensor> step_latents;
  FeatureCache feature_cache(o.cache_interval, o.cache_branch, scheduler);
  SamplingHooks hooks;
  hooks.feature_cache = &feature_cache;  // interval 1: plain forward() calls, timed
  hooks.before_unet = [&](std::int64_t i, std::int64_t t, const at::Tensor& latents) {
    out.trace.timesteps.push_back(t);
    out.trace.unet.push_back(is_inpaint_iter(i) ? 1 : 0);
    if (is_inpaint_iter(i) || !o.blend) {
      out.trace.blend.push_back(0);
      out.trace.mask.push_back(0);
      return latents;
    }
    const at::Tensor noised_truth = scheduler.add_noise(gt_latents, noise, t);
    const bool use_check = check_l.defined() && i < check_iters;
    const at::Tensor& mask = use_check ? check_l : update_l;
    out.trace.blend.push_back(1);
    out.trace.mask.push_back(use_check ? 2 : 1);
    return latents * mask + noised_truth * (1 - mask);
  };
  hooks.choose_unet = [&](std::int64_t i, std::int64_t) {
    return is_inpaint_iter(i) ? UNetCall{m.inpaint_unet, inpaint_extra} : UNetCall{m.depth_unet, depth2};
  };
  hooks.after_step = [&](std::int64_t i, std::int64_t, const at::Tensor&, const at::Tensor&, const at::Tensor& lat) {
    if (keep_intermediates) step_latents.push_back(lat);
    out.trace.full_pass.push_back(feature_cache.last_was_full() ? 1 : 0);
    if (on_step) on_step(static_cast<int>(i), static_cast<int>(n));
  };
  const auto loop_start = SteadyClock::now();
  out.latents = run_guided_loop(scheduler, ts, in.latents_init.to(at::kFloat), in.text_embeddings.to(at::kFloat),
                                o.guidance_scale, hooks);

  out.denoise_seconds = seconds_since(loop_start);
  out.full_unet_passes = feature_cache.full_passes();
  out.cached_unet_passes = feature_cache.cached_passes();
  out.full_unet_seconds = feature_cache.full_seconds();
  out.cached_unet_seconds = feature_cache.cached_seconds();

  // decode_latents: the reference multiplies by 1 / 0.18215 (not a division).
  vae_start = SteadyClock::now();
  if (m.tiny_vae) {
    out.decoded = decode_tiny_latents(*m.tiny_vae, out.latents);
  } else {
    const auto& p = m.vae->parameters();
    const auto dtype = p.empty() ? at::kFloat : p.front().scalar_type();
    const auto device = p.empty() ? at::Device(at::kCPU) : p.front().device();
    out.decoded =
        m.vae->decode((out.latents * (1.0 / m.vae->scaling_factor())).to(device, dtype)).to(at::kCPU, at::kFloat);
  }
  out.target_rgb = (out.decoded / 2 + 0.5).clamp(0, 1);
  out.vae_seconds += seconds_since(vae_start);
  if (keep_intermediates) {
    inter["depth_latent"] = depth;
    inter["update_mask_latent"] = update_l;
    if (check_l.defined()) inter["check_mask_latent"] = check_l;
    inter["image_pm1"] = enc["image_pm1"];
    inter["gt_latents"] = gt_latents;
    inter["step_latents"] = at::stack(step_latents);
  }
  return out;
}

}  // namespace texture::diffusion
