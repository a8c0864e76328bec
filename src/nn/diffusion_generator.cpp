#include "nn/diffusion_generator.h"

#include <torch/torch.h>

#include <filesystem>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/file_util.h"
#include "core/seed_mix.h"
#include "core/stopwatch.h"
#include "nn/diffusion/clip_text.h"
#include "nn/diffusion/concept.h"
#include "nn/diffusion/deep_cache.h"
#include "nn/diffusion/image_tensor.h"
#include "nn/diffusion/runtime.h"
#include "nn/diffusion/schedulers.h"
#include "nn/diffusion/texture_sampler.h"
#include "nn/diffusion/tiny_autoencoder.h"
#include "nn/diffusion/unet.h"
#include "nn/diffusion/vae.h"
#include "nn/diffusion/weights.h"
#include "models/model_folder.h"
#include "models/tokenizer.h"
#include "paint/depth_prep.h"
#include "nn/adam/projection_adam.h"

namespace fs = std::filesystem;

namespace texture {
namespace {

using namespace texture::diffusion;
using namespace texture::models;

std::string scheduler_class(const std::string& name) {
  if (name == "pndm") return "PNDMScheduler";
  if (name == "ddim") return "DDIMScheduler";
  if (name == "dpmsolver++" || name == "dpm") return "DPMSolverMultistepScheduler";
  fail("unknown scheduler '" + name + "' (pndm | ddim | dpmsolver++)");
}

// "{prompt}, {direction} view", or the prompt with "{}" replaced (the reference's format), or
// with a concept's view token in place of "<D_v>" (the direction word without a concept).
std::string view_prompt(const std::string& prompt, const std::string& direction, const Concept* learned) {
  std::string with_token = prompt;
  const ConceptToken* token = learned ? learned->manifest.view_token(direction) : nullptr;
  if (substitute_view_token(with_token, token ? token->token : direction)) return with_token;
  const auto brace = prompt.find("{}");
  if (brace != std::string::npos) return prompt.substr(0, brace) + direction + prompt.substr(brace + 2);
  return prompt + ", " + direction + " view";
}

}  // namespace

bool needs_inpainting_model(const MethodConfig& config) {
  return parse_paint_mode(config.guide.mode).inpainting && config.guide.use_inpainting &&
         config.camera.views.size() > 1;
}

struct DiffusionViewGenerator::Impl {
  MethodConfig config;
  c10::Device device{c10::kCPU};
  c10::ScalarType dtype = c10::kFloat;
  ModelFolder depth_folder;
  std::string depth_unet_dir;  // the concept's fine-tuned UNet, or the depth model's
  std::string inpaint_unet_dir;
  TokenizerMode tokenizer_mode = TokenizerMode::HfSd2;
  std::unique_ptr<ClipTokenizer> tokenizer;
  CLIPTextModel text_encoder{nullptr};
  UNet2DConditionModel depth_unet{nullptr}, inpaint_unet{nullptr};
  AutoencoderKL vae{nullptr};
  TinyAutoencoder tiny_vae{nullptr};  // diffusion.vae "tiny": replaces `vae`, which is not loaded
  std::string tiny_vae_dir;
  SchedulerConfig folder_scheduler_config, scheduler_config;  // as in the folder; with the config's class
  std::map<std::string, at::Tensor> embeddings;               // by negative and view prompt
  std::optional<Concept> learned;
  std::map<std::string, double> seconds;

  at::Tensor encode_text(const std::string& text) {
    const auto ids = tokenizer->tokenize_padded(text, tokenizer_mode);
    const at::Tensor t = torch::tensor(ids, torch::kLong).unsqueeze(0).to(device);
    return text_encoder->forward(t);
  }

  std::int64_t vae_factor() const { return tiny_vae ? tiny_vae->downsample_factor() : vae->downsample_factor(); }
  std::int64_t latent_channels() const {
    return tiny_vae ? tiny_vae->config().latent_channels : vae->config().latent_channels;
  }

  const at::Tensor& embeddings_for(const std::string& direction) {
    // By negative and view prompt: a batch (use_config) keeps them for every item.
    const std::string prompt = view_prompt(config.guide.prompt, direction, learned ? &*learned : nullptr);
    const std::string key = config.guide.negative_prompt + '\n' + prompt;
    auto it = embeddings.find(key);
    if (it != embeddings.end()) return it->second;
    const auto t0 = SteadyClock::now();
    torch::NoGradGuard no_grad;
    // Classifier-free guidance batch: [uncond (negative prompt), cond].
    const at::Tensor e = torch::cat({encode_text(config.guide.negative_prompt), encode_text(prompt)});
    seconds["text_encoder"] += seconds_since(t0);
    return embeddings.emplace(key, e).first->second;
  }
};

DiffusionViewGenerator::DiffusionViewGenerator(const MethodConfig& config, const DiffusionModelPaths& paths)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.config = config;
  install_adam_projection();  // projection.solver "adam" (the reference's solver, libtorch)
  init_torch_runtime();
  m.device = choose_device("auto");
  m.dtype = parse_dtype(config.guide.dtype, m.device);
  const auto t0 = SteadyClock::now();
  m.depth_folder = ModelFolder::open(paths.depth_model, "", 5);
  if (needs_inpainting_model(config)) {
    if (paths.inpaint_model.empty()) fail("the inpainting model is required (--inpaint-model) for this mode");
    m.inpaint_unet_dir = ModelFolder::open(paths.inpaint_model, "", 9).unet;
  }
  m.tokenizer = std::make_unique<ClipTokenizer>(ClipTokenizer::load(m.depth_folder.tokenizer));
  m.tokenizer_mode = tokenizer_mode_of_folder(m.depth_folder.tokenizer);
  // Both UNets share the depth model's VAE and text encoder, as in the reference.
  m.text_encoder = load_clip_text(m.depth_folder.text_encoder, m.dtype, m.device);
  if (!paths.concept_dir.empty()) {
    m.learned = load_concept(paths.concept_dir);
    apply_concept_tokens(*m.learned, *m.tokenizer, *m.text_encoder);
  }
  m.depth_unet_dir = m.learned ? m.learned->unet_dir() : m.depth_folder.unet;
  m.depth_unet = load_unet(m.depth_unet_dir, m.dtype, m.device, 5);
  if (!m.inpaint_unet_dir.empty()) m.inpaint_unet = load_unet(m.inpaint_unet_dir, m.dtype, m.device, 9);
  if (config.diffusion.vae == "tiny") {
    m.tiny_vae_dir = resolve_model_location(paths.tiny_vae.empty() ? kTinyAutoencoderRepo : paths.tiny_vae);
    m.tiny_vae = load_tiny_autoencoder(m.tiny_vae_dir, m.dtype, m.device);
  } else {
    m.vae = load_vae(m.depth_folder.vae, m.dtype, m.device);
    m.vae->eval();
  }
  m.text_encoder->eval();
  m.depth_unet->eval();
  if (m.inpaint_unet) m.inpaint_unet->eval();
  // A cache branch the UNets do not have fails here, not at the first cached step.
  const CacheBranch branch = CacheBranch::from_id(config.diffusion.cache_branch);
  branch.check(m.depth_unet->config());
  if (m.inpaint_unet) branch.check(m.inpaint_unet->config());
  m.folder_scheduler_config = SchedulerConfig::load(m.depth_folder.scheduler);
  m.scheduler_config = m.folder_scheduler_config.with_class(scheduler_class(config.guide.scheduler));
  m.seconds["load"] = seconds_since(t0);
  const std::int64_t factor = m.vae_factor();
  if (config.crop.image_size % factor != 0)
    fail("crop.image_size " + std::to_string(config.crop.image_size) + " is not a multiple of the VAE factor " +
         std::to_string(factor));
}

DiffusionViewGenerator::~DiffusionViewGenerator() = default;

void DiffusionViewGenerator::use_config(const MethodConfig& config) {
  Impl& m = *impl_;
  if (parse_dtype(config.guide.dtype, m.device) != m.dtype) fail("use_config: another dtype needs other models");
  if (needs_inpainting_model(config) && !m.inpaint_unet) fail("use_config: the inpainting UNet is not loaded");
  if (config.diffusion.vae != m.config.diffusion.vae) fail("use_config: another diffusion.vae needs other models");
  const std::int64_t factor = m.vae_factor();
  if (config.crop.image_size % factor != 0)
    fail("crop.image_size " + std::to_string(config.crop.image_size) + " is not a multiple of the VAE factor " +
         std::to_string(factor));
  m.scheduler_config = m.folder_scheduler_config.with_class(scheduler_class(config.guide.scheduler));
  m.config = config;
  m.seconds = {{"load", 0.0}};  // the models were loaded for an earlier run
}

std::string DiffusionViewGenerator::describe() const {
  const Impl& m = *impl_;
  std::ostringstream s;
  const std::string dt = dtype_label(m.dtype);
  s << "models (" << dt << ", " << m.device.str() << "):\n";
  if (m.learned) {
    const std::size_t n = m.learned->manifest.tokens.size();
    s << "  concept        " << m.learned->dir << ": " << n << (n == 1 ? " token" : " tokens");
    // A concept from unlabelled photos has no view tokens: <D_v> then becomes the plain word.
    bool views = false;
    for (const auto& t : m.learned->manifest.tokens) views = views || t.role == "view";
    if (!views) s << " (no view tokens: <D_v> in the prompt becomes the direction word, e.g. \"front\")";
    s << "\n";
  }
  s << "  depth UNet     " << m.depth_unet_dir << ": " << describe_model_size(model_size(*m.depth_unet)) << "\n";
  if (m.inpaint_unet)
    s << "  inpaint UNet   " << m.inpaint_unet_dir << ": " << describe_model_size(model_size(*m.inpaint_unet)) << "\n";
  if (m.tiny_vae)
    s << "  tiny VAE       " << m.tiny_vae_dir << ": " << describe_model_size(model_size(*m.tiny_vae)) << "\n";
  else
    s << "  VAE            " << m.depth_folder.vae << ": " << describe_model_size(model_size(*m.vae)) << "\n";
  if (m.config.diffusion.cache_interval > 1)
    s << "  DeepCache      a full UNet pass every " << m.config.diffusion.cache_interval << " steps, branch "
      << m.config.diffusion.cache_branch << "\n";
  s << "  text encoder   " << m.depth_folder.text_encoder << ": " << describe_model_size(model_size(*m.text_encoder))
    << "\n";
  s << "  loaded in " << m.seconds.at("load") << " s\n";
  return s.str();
}

std::map<std::string, double> DiffusionViewGenerator::seconds_by_part() const { return impl_->seconds; }

Image DiffusionViewGenerator::generate(const ViewDiffusionInput& input, const std::function<void(int, int)>& on_step) {
  Impl& m = *impl_;
  torch::NoGradGuard no_grad;
  TextureSamplerInputs in;
  in.text_embeddings = m.embeddings_for(input.direction);  // timed as "text_encoder"
  const auto t0 = SteadyClock::now();
  in.image = image_to_tensor(input.rgb_crop);
  in.latent_size = m.config.crop.image_size / m.vae_factor();
  // The depth preparation of paint/depth_prep.h: the code the reference fixture checks.
  const Image depth_latent = prepare_depth(input.depth_crop, static_cast<int>(in.latent_size));
  in.depth_latent = image_to_tensor(depth_latent);
  in.update_mask = mask_to_tensor(input.update_crop);
  if (!input.checker_mask.empty()) in.check_mask = mask_to_tensor(input.checker_mask);
  in.image_size = m.config.crop.image_size;
  // The same seeded noise for every view (METHOD.md s4.4); the posterior draws depend on the
  // view only, so a resumed run draws exactly what an uninterrupted one would.
  const auto seed = static_cast<std::uint64_t>(m.config.guide.seed);
  in.draw_missing_noise(m.latent_channels(), seed,
                        seed * kGoldenGamma + static_cast<std::uint64_t>(input.view_index) + 1);
  TextureSamplerOptions options = TextureSamplerOptions::from_config(m.config.guide, input.view_index > 0);
  options.use_inpaint = input.use_inpainting;
  options.blend = input.blend_keep;
  options.cache_interval = m.config.diffusion.cache_interval;
  options.cache_branch = m.config.diffusion.cache_branch;
  TextureSamplerModels models{m.depth_unet.get(), m.inpaint_unet ? m.inpaint_unet.get() : nullptr,
                              m.vae ? m.vae.get() : nullptr, m.tiny_vae ? m.tiny_vae.get() : nullptr};
  auto scheduler = make_scheduler(m.scheduler_config);
  const TextureSamplerResult r = texture_img2img_step(models, *scheduler, in, options, on_step);
  const double total = seconds_since(t0);
  m.seconds["unet_loop"] += r.denoise_seconds;
  m.seconds["vae"] += r.vae_seconds;
  m.seconds["unet_full"] += r.full_unet_seconds;
  m.seconds["unet_cached"] += r.cached_unet_seconds;
  m.seconds["sampling_other"] += total - r.denoise_seconds - r.vae_seconds;
  return tensor_to_image(r.target_rgb);
}

GeneratorLoader diffusion_generator_loader(std::unique_ptr<DiffusionViewGenerator>& slot) {
  return [&slot](const MethodConfig& config, const DiffusionModelPaths& paths) -> ViewGenerator& {
    slot = std::make_unique<DiffusionViewGenerator>(config, paths);
    return *slot;
  };
}

}  // namespace texture
