#include "nn/tools/debug_runners.h"

#include "nn/tools/case_inputs.h"

#include <ATen/ATen.h>
#include <torch/utils.h>

#include "core/error.h"
#include "nn/tools/case_file.h"
#include "nn/diffusion/clip_text.h"
#include "nn/diffusion/depth2img.h"
#include "nn/diffusion/runtime.h"
#include "nn/diffusion/schedulers.h"
#include "nn/diffusion/texture_sampler.h"
#include "models/tokenizer.h"
#include "nn/diffusion/unet.h"
#include "nn/diffusion/vae.h"
#include "nn/diffusion/weights.h"

namespace texture::diffusion {
using models::ClipTokenizer;
namespace {

void write(SafetensorsWriter& w, const std::string& path) {
  w.set_metadata("format", "pt");
  w.write(path);
}

at::Tensor ids_tensor(const std::vector<std::int64_t>& v) { return at::tensor(v, at::kLong); }

// The prompt of a case: metadata "prompt", else "prompt '...'" at the end of its title.
std::string case_prompt(const CaseFile& c) {
  const auto& md = c.file().metadata();
  if (auto it = md.find("prompt"); it != md.end()) return it->second;
  if (auto it = md.find("title"); it != md.end()) {
    const auto& title = it->second;
    const auto at = title.rfind("prompt '");
    if (at != std::string::npos && title.size() > at + 8 && title.back() == '\'')
      return title.substr(at + 8, title.size() - at - 9);
  }
  fail_file(c.path(), "the case names no prompt; give --prompt");
}

}  // namespace

void run_text_encoder_case(const std::string& model_dir, const std::string& case_path, const std::string& out_path,
                           const RunnerDevice& rd) {
  init_torch_runtime(rd.threads);
  torch::NoGradGuard no_grad;
  const auto device = choose_device(rd.device);
  const auto dtype = parse_dtype(rd.dtype, device);
  CaseFile c(case_path);
  auto model = load_clip_text(model_dir, dtype, device);
  const auto out = model->forward_all(c.tensor("input_ids"));
  SafetensorsWriter w;
  add_tensor(w, "last_hidden_state", out.last_hidden_state);
  add_tensor(w, "pooler_output", out.pooler_output);
  for (std::size_t i = 0; i < out.hidden_states.size(); ++i)
    add_tensor(w, "hidden_states." + std::to_string(i), out.hidden_states[i]);
  write(w, out_path);
}

void run_scheduler_case(const std::string& scheduler_dir, const std::string& case_path, const std::string& out_path) {
  init_torch_runtime();
  torch::NoGradGuard no_grad;
  const auto config = SchedulerConfig::load(scheduler_dir);
  auto s = make_scheduler(config);
  CaseFile c(case_path);
  SafetensorsWriter w;
  bool handled = false;
  if (c.has("betas") || c.has("alphas_cumprod")) {
    add_tensor(w, "betas", s->betas());
    add_tensor(w, "alphas_cumprod", s->alphas_cumprod());
    add_tensor(w, "final_alpha_cumprod", s->final_alpha_cumprod().reshape({1}));
    handled = true;
  }
  if (c.has("original_samples")) {
    add_tensor(w, "noisy_samples", s->add_noise(c.tensor("original_samples"), c.tensor("noise"), c.tensor("timesteps")));
    handled = true;
  }
  if (c.has("sample_0") && c.has("model_outputs")) {
    const auto given = c.file().get("timesteps").to_i64();
    // PNDM's list has one entry more than the step count (the repeated second timestep).
    const auto n = static_cast<std::int64_t>(given.size()) - (config.class_name == "PNDMScheduler" ? 1 : 0);
    s->set_timesteps(n);
    if (s->timesteps() != given)
      fail_file(case_path, "timesteps differ from the scheduler's for " + std::to_string(n) + " steps (wrong config?)");
    const auto outputs = c.tensor("model_outputs");
    if (outputs.size(0) != static_cast<std::int64_t>(given.size()))
      fail_file(case_path, "model_outputs has " + std::to_string(outputs.size(0)) + " entries, expected " +
                               std::to_string(given.size()));
    auto sample = c.tensor("sample_0");
    std::vector<at::Tensor> prev;
    for (std::size_t i = 0; i < given.size(); ++i) {
      sample = s->step(outputs[static_cast<std::int64_t>(i)], given[i], sample);
      prev.push_back(sample);
    }
    add_tensor(w, "prev_samples", at::stack(prev));
    add_tensor(w, "timesteps", ids_tensor(s->timesteps()));
    if (config.class_name == "DPMSolverMultistepScheduler") add_tensor(w, "sigmas", scheduler_sigmas(*s));
    handled = true;
  }
  if (!handled) fail_file(case_path, "not a scheduler case (no sample_0 / original_samples / alphas_cumprod)");
  write(w, out_path);
}

void run_depth2img_case(const Depth2ImgRunnerPaths& p, const std::string& case_path, const std::string& out_path,
                        const RunnerDevice& rd) {
  init_torch_runtime(rd.threads);
  torch::NoGradGuard no_grad;
  const auto device = choose_device(rd.device);
  const auto dtype = parse_dtype(rd.dtype, device);
  CaseFile c(case_path);
  auto unet = load_unet(p.unet, dtype, device, 0);
  auto vae = load_vae(p.vae, dtype, device);
  auto te = load_clip_text(p.text_encoder, dtype, device);
  const auto tok = ClipTokenizer::load(p.tokenizer);
  auto sched = make_scheduler(SchedulerConfig::load(p.scheduler));

  Depth2ImgRequest r;
  r.prompt = p.prompt.empty() ? case_prompt(c) : p.prompt;
  r.negative_prompt = p.negative_prompt;
  // The ids must be the case's: a wrong prompt or tokenizer would make every output differ.
  const auto max_len = static_cast<int>(te->config().max_position_embeddings);
  if (c.has("input_ids_cond") && tok.tokenize_padded(r.prompt, r.tokenizer_mode, max_len) != c.file().get("input_ids_cond").to_i64())
    fail_file(case_path, "the prompt '" + r.prompt + "' does not tokenise to the case's input_ids_cond");
  if (c.has("input_ids_uncond") &&
      tok.tokenize_padded(r.negative_prompt, r.tokenizer_mode, max_len) != c.file().get("input_ids_uncond").to_i64())
    fail_file(case_path, "the negative prompt does not tokenise to the case's input_ids_uncond");
  read_depth2img_case(c, r);
  const auto res = run_depth2img({unet.get(), vae.get(), te.get(), &tok}, *sched, r, /*keep_intermediates=*/true);

  SafetensorsWriter w;
  add_tensor(w, "latents", res.latents);
  add_tensor(w, "decoded", res.decoded);
  add_tensor(w, "image_out", res.image_out);
  add_tensor(w, "timesteps", ids_tensor(res.timesteps));
  add_tensor(w, "input_ids_cond", ids_tensor(tok.tokenize_padded(r.prompt, r.tokenizer_mode, max_len)).reshape({1, -1}));
  add_tensor(w, "input_ids_uncond",
             ids_tensor(tok.tokenize_padded(r.negative_prompt, r.tokenizer_mode, max_len)).reshape({1, -1}));
  for (const auto& [name, t] : res.intermediates) add_tensor(w, "intermediate." + name, t);
  write(w, out_path);
}

void run_img2img_step_case(const std::string& unet_dir, const std::string& inpaint_unet_dir, const std::string& vae_dir,
                           const std::string& scheduler_dir, const std::string& case_path, const std::string& out_path,
                           const RunnerDevice& rd) {
  init_torch_runtime(rd.threads);
  torch::NoGradGuard no_grad;
  const auto device = choose_device(rd.device);
  const auto dtype = parse_dtype(rd.dtype, device);
  CaseFile c(case_path);
  TextureSamplerOptions o = TextureSamplerOptions::from_config(GuideConfig{}, c.integer("use_inpaint") != 0);
  o.guidance_scale = c.number("guidance_scale");
  o.strength = c.number("strength");
  o.num_inference_steps = c.integer("num_inference_steps");
  o.check_mask_fraction = c.number("check_mask_iters");

  auto unet = load_unet(unet_dir, dtype, device, 0);
  UNet2DConditionModel inpaint{nullptr};
  if (o.use_inpaint) {
    if (inpaint_unet_dir.empty()) fail_file(case_path, "uses the inpainting UNet; give --inpaint-unet");
    inpaint = load_unet(inpaint_unet_dir, dtype, device, 0);
  }
  auto vae = load_vae(vae_dir, dtype, device);
  SchedulerConfig sc;
  if (scheduler_dir.empty()) {  // StableDiffusion.__init__ of the reference
    sc.class_name = "PNDMScheduler";
    sc.beta_start = 0.00085;
    sc.beta_end = 0.012;
    sc.beta_schedule = "scaled_linear";
    sc.num_train_timesteps = 1000;
    sc.steps_offset = 1;
    sc.skip_prk_steps = true;
    sc.set_alpha_to_one = false;  // PNDM's default: the last step uses alphas_cumprod[0]
  } else {
    sc = SchedulerConfig::load(scheduler_dir);
  }
  auto sched = make_scheduler(sc);

  const TextureSamplerInputs in = read_texture_sampler_case(c);
  const auto res = texture_img2img_step({unet.get(), inpaint ? inpaint.get() : nullptr, vae.get()}, *sched, in, o, {},
                                        /*keep_intermediates=*/true);

  SafetensorsWriter w;
  add_tensor(w, "latents", res.latents);
  add_tensor(w, "target_rgb", res.target_rgb);
  add_tensor(w, "trace.timesteps", ids_tensor(res.trace.timesteps));
  add_tensor(w, "trace.unet", ids_tensor(res.trace.unet));
  add_tensor(w, "trace.blend", ids_tensor(res.trace.blend));
  add_tensor(w, "trace.mask", ids_tensor(res.trace.mask));
  add_tensor(w, "intermediate.decoded", res.decoded);
  for (const auto& [name, t] : res.intermediates) {
    if (name == "step_latents") continue;
    const bool binary = name == "update_mask_latent" || name == "check_mask_latent";
    if (binary) {  // masks as 0/1 U8, as the fixture stores them
      const auto u8 = t.to(at::kByte).contiguous();
      std::vector<std::int64_t> shape(u8.sizes().begin(), u8.sizes().end());
      w.add("intermediate." + name, DType::U8, shape, u8.data_ptr<std::uint8_t>(), static_cast<std::size_t>(u8.numel()));
    } else {
      add_tensor(w, "intermediate." + name, t);
    }
  }
  const auto& steps = res.intermediates.at("step_latents");
  const auto flat = steps.flatten(1).abs();
  add_tensor(w, "intermediate.step_latents_absmean_absmax", at::stack({flat.mean(1), std::get<0>(flat.max(1))}, 1));
  if (c.has("intermediate.step_latents_sel_index")) {
    const auto sel = c.tensor("intermediate.step_latents_sel_index");
    if (sel.min().item<std::int64_t>() < 0 || sel.max().item<std::int64_t>() >= steps.size(0))
      fail_file(case_path, "step_latents_sel_index out of range");
    add_tensor(w, "intermediate.step_latents_sel", steps.index_select(0, sel));
    add_tensor(w, "intermediate.step_latents_sel_index", sel);
  }
  write(w, out_path);
}

void read_depth2img_case(const CaseFile& c, Depth2ImgRequest& r) {
  r.image = c.tensor("image");
  r.depth_map = c.tensor("depth_map");
  r.posterior_noise = c.tensor("posterior_noise");
  r.noise = c.tensor("noise");
  r.strength = c.number("strength");
  r.num_inference_steps = c.integer("num_inference_steps");
  r.guidance_scale = c.number("guidance_scale");
}

TextureSamplerInputs read_texture_sampler_case(const CaseFile& c) {
  TextureSamplerInputs in;
  in.text_embeddings = c.tensor("text_embeddings");
  in.image = c.tensor("inputs");
  in.depth = c.tensor("depth_mask");
  in.update_mask = c.tensor("update_mask");
  if (c.has("check_mask")) in.check_mask = c.tensor("check_mask");
  in.image_size = c.integer("image_size");
  in.latent_size = c.integer("latent_size");
  in.posterior_noise = c.tensor("posterior_noise");
  if (c.has("masked_posterior_noise")) in.masked_posterior_noise = c.tensor("masked_posterior_noise");
  in.noise = c.tensor("noise");
  in.latents_init = c.tensor("latents_init");
  return in;
}

}  // namespace texture::diffusion
