#include "nn/training/trainer.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <sstream>

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <ATen/autocast_mode.h>
#include <nlohmann/json.hpp>
#include <torch/types.h>
#include <torch/nn/utils/clip_grad.h>
#include <torch/optim/adamw.h>
#include <torch/serialize.h>
#include <torch/csrc/autograd/function.h>
#include <torch/csrc/autograd/function_hook.h>
#include <torch/csrc/autograd/variable.h>

#include "core/error.h"
#include "core/file_util.h"
#include "core/interrupt.h"
#include "core/progress.h"
#include "core/seed_mix.h"
#include "nn/diffusion/autocast_kernels.h"
#include "nn/diffusion/clip_text.h"
#include "nn/diffusion/concept.h"
#include "nn/diffusion/image_tensor.h"
#include "models/model_folder.h"
#include "models/model_identity.h"
#include "nn/diffusion/runtime.h"
#include "nn/diffusion/schedulers.h"
#include "models/tokenizer.h"
#include "nn/diffusion/unet.h"
#include "nn/diffusion/vae.h"
#include "nn/training/adamw8bit.h"
#include "transfer/dataset.h"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace texture {
namespace {

using namespace texture::diffusion;
using namespace texture::models;

// The autocast weight cache off for a training step (forward and backward): the cache keeps a
// bfloat16 copy of every UNet weight (1.7 GB at full size) until the autocast scope ends, while
// the graph already holds the copies it needs (and a checkpointed forward, under no-grad,
// needs none). The checkpointed recomputation runs without the cache itself
// (nn/diffusion/checkpointing.cpp).
class AutocastCacheOff {
 public:
  AutocastCacheOff() : saved_(at::autocast::is_autocast_cache_enabled()) {
    at::autocast::set_autocast_cache_enabled(false);
  }
  ~AutocastCacheOff() { at::autocast::set_autocast_cache_enabled(saved_); }
  AutocastCacheOff(const AutocastCacheOff&) = delete;
  AutocastCacheOff& operator=(const AutocastCacheOff&) = delete;

 private:
  bool saved_;
};

// A UNet gradient kept in bfloat16, with the float32 norm of the float32 gradient it came
// from (what gradient clipping needs, without widening the stored one again).
struct StoredGradient {
  at::Tensor grad;  // bfloat16
  at::Tensor norm;  // float32 scalar; undefined after a second gradient was summed in
};

// Runs after the gradient of `param` has been accumulated (a post hook of its AccumulateGrad
// node; a tensor hook may not change the dtype): moves it into bfloat16 storage, so that at
// most one float32 gradient exists at a time during the backward pass.
class MoveGradientToBf16 : public torch::autograd::FunctionPostHook {
 public:
  MoveGradientToBf16(at::Tensor param, StoredGradient* store) : param_(std::move(param)), store_(store) {}
  torch::autograd::variable_list operator()(const torch::autograd::variable_list& outputs,
                                            const torch::autograd::variable_list& /*inputs*/) override {
    at::Tensor& grad = param_.mutable_grad();
    if (grad.defined()) {
      if (!store_->grad.defined()) {
        store_->norm = grad.norm(2);
        store_->grad = grad.to(at::kBFloat16);
      } else {  // a second gradient in one pass (none of the UNet's weights is used twice)
        store_->grad = (store_->grad.to(at::kFloat) + grad).to(at::kBFloat16);
        store_->norm.reset();
      }
      grad.reset();
    }
    return outputs;
  }

 private:
  at::Tensor param_;
  StoredGradient* store_;
};
using GradAccumulator = decltype(torch::autograd::impl::grad_accumulator(std::declval<const at::Tensor&>()));

std::string resolve_optimizer(const std::string& choice, const c10::Device& device) {
  if (choice == "auto") return device.is_cpu() ? "adamw8bit" : "adamw";
  if (choice == "adamw8bit" && !device.is_cpu())
    fail("config: transfer.optimizer adamw8bit runs on the CPU only; use adamw (or auto) with --device cuda");
  if (choice != "adamw" && choice != "adamw8bit")
    fail("config: transfer.optimizer must be auto, adamw or adamw8bit, not '" + choice + "'");
  return choice;
}

std::string canonical_model(const std::string& spec) {
  std::error_code ec;
  const auto p = fs::weakly_canonical(resolve_model_location(spec), ec);
  return ec ? spec : p.string();
}

}  // namespace

struct ConceptTrainer::Impl {
  MethodConfig config;
  TrainerOptions options;
  c10::Device device{c10::kCPU};
  c10::ScalarType compute = c10::kFloat;
  std::string base_model;
  ModelIdentity base_identity;
  ModelFolder folder;
  std::optional<ClipTokenizer> tokenizer;
  TokenizerMode mode = TokenizerMode::HfSd2;
  CLIPTextModel text{nullptr};
  UNet2DConditionModel unet{nullptr};
  AutoencoderKL vae{nullptr};
  std::unique_ptr<Scheduler> scheduler;
  bool v_prediction = false;
  std::vector<ConceptToken> tokens;
  std::int64_t base_rows = 0;
  at::Tensor base_table;  // the stock rows, restored after every step
  std::vector<at::Tensor> params;
  std::string optimizer_kind;                         // adamw | adamw8bit (recorded in training/state.json)
  std::unique_ptr<torch::optim::AdamW> optimizer;     // adamw
  std::unique_ptr<training::BlockwiseAdamW> optimizer8;  // adamw8bit
  std::int64_t steps_done = 0;
  std::uint64_t seed = 0;
  std::vector<float> history;   // loss of every step so far
  double loss_scale = 65536.0;  // fp16 only
  int good_steps = 0;

  const ConceptToken& view_token(const std::string& direction) const {
    bool any_view = false;
    for (const auto& t : tokens) {
      if (t.role == "view" && t.direction == direction) return t;
      any_view = any_view || t.role == "view";
    }
    if (!any_view)
      fail("training example: direction '" + direction +
           "' but the concept has no view tokens (it was started from unlabelled photos)");
    fail("training example: unknown direction '" + direction + "' (front, left, back, right, overhead, bottom)");
  }
  const ConceptToken& texture_token() const {
    for (const auto& t : tokens)
      if (t.role == "texture") return t;
    fail("concept: no texture token");
  }
  std::string prompt(const std::string& direction) const {
    if (direction.empty()) return "a photo of a " + texture_token().token;  // a photo without a view
    return "a " + view_token(direction).token + " photo of a " + texture_token().token;
  }
  at::Tensor encode(const std::string& text_prompt) {
    const auto ids = tokenizer->tokenize_padded(text_prompt, mode);
    return text->forward(at::tensor(ids, at::kLong).unsqueeze(0).to(device));
  }

  // The mean embedding of `word`'s tokens: a multi-token word still gives one starting row.
  at::Tensor word_embedding(const std::string& word) {
    const auto ids = tokenizer->encode(word, mode);
    if (ids.empty()) fail("init word '" + word + "' has no tokens");
    torch::NoGradGuard no_grad;
    return text->token_embedding().index_select(0, at::tensor(ids, at::kLong).to(device)).to(at::kFloat).mean(0);
  }

  at::Tensor compute_loss(const TrainExample& ex, std::int64_t step) {
    const std::int64_t f = vae->downsample_factor();
    if (ex.image.channels != 3 || ex.image.width != ex.image.height || ex.image.width % f != 0 || ex.image.width == 0)
      fail("training example: the image must be square, RGB, with a side that is a multiple of " + std::to_string(f));
    const std::int64_t h = ex.image.width / f;
    if (ex.depth.channels != 1 || ex.depth.width != h || ex.depth.height != h)
      fail("training example: the depth must be " + std::to_string(h) + "x" + std::to_string(h) + "x1");
    if (h % unet->spatial_multiple() != 0)
      fail("training example: latent size " + std::to_string(h) + " is not a multiple of " +
           std::to_string(unet->spatial_multiple()));
    const std::string prompt_text = prompt(ex.direction);

    // Every draw of this step from (seed, step), on the CPU, so a resume draws the same.
    auto gen =
        at::make_generator<at::CPUGeneratorImpl>(splitmix64(seed ^ splitmix64(static_cast<std::uint64_t>(step))));
    const std::int64_t T = scheduler->config().num_train_timesteps;
    const std::int64_t C = vae->config().latent_channels;
    const at::Tensor t = at::randint(0, T, {1}, gen, at::TensorOptions().dtype(at::kLong));
    const at::Tensor posterior_noise = at::randn({1, C, h, h}, gen, at::TensorOptions().dtype(at::kFloat)).to(device);
    const at::Tensor noise = at::randn({1, C, h, h}, gen, at::TensorOptions().dtype(at::kFloat)).to(device);
    const at::Tensor acp = scheduler->alphas_cumprod().index({t}).reshape({});
    const double sqrt_a = acp.sqrt().item<float>(), sqrt_1ma = (1 - acp).sqrt().item<float>();

    AutocastScope autocast(device, compute);
    at::Tensor latents;
    {
      torch::NoGradGuard no_grad;
      const at::Tensor x = image_to_tensor(ex.image).to(device) * 2 - 1;
      latents = (vae->encode(x).sample(posterior_noise) * vae->scaling_factor()).to(at::kFloat);
    }
    const at::Tensor noisy = latents * sqrt_a + noise * sqrt_1ma;
    const at::Tensor target = v_prediction ? noise * sqrt_a - latents * sqrt_1ma : noise;
    const at::Tensor depth = image_to_tensor(ex.depth).to(device);
    const at::Tensor context = encode(prompt_text);
    const at::Tensor pred = unet->forward(at::cat({noisy, depth}, 1), t.to(device), context);
    return at::mse_loss(pred.to(at::kFloat), target);
  }

  void restore_stock_rows() {
    torch::NoGradGuard no_grad;
    text->token_embedding().narrow(0, 0, base_rows).copy_(base_table);
  }

  // The optimisation step after backward(); false when an fp16 overflow skipped it.
  bool apply_gradients() {
    auto& table = text->token_embedding();
    {
      torch::NoGradGuard no_grad;
      // The stock rows are not trained: their gradient must not take part in the clipping.
      if (table.grad().defined()) table.mutable_grad().narrow(0, 0, base_rows).zero_();
    }
    if (compute == at::kHalf) {
      torch::NoGradGuard no_grad;
      bool finite = true;
      for (auto& p : params)
        if (p.grad().defined()) {
          p.mutable_grad().div_(loss_scale);
          finite = finite && at::isfinite(p.grad()).all().item<bool>();
        }
      if (!finite) {  // dynamic loss scaling, as torch.cuda.amp.GradScaler: halve and skip
        loss_scale /= 2;
        good_steps = 0;
        return false;  // the next step's zero_grad drops these gradients
      }
      if (++good_steps == 2000) loss_scale *= 2, good_steps = 0;
    }
    if (optimizer8) {
      const float coefficient = clip_coefficient();
      hand_bf16_gradients_over();
      optimizer8->step(coefficient);
    } else
      (void)torch::nn::utils::clip_grad_norm_(params, config.transfer.max_grad_norm);
    if (optimizer) optimizer->step();
    restore_stock_rows();
    return true;
  }

  // torch::nn::utils::clip_grad_norm_'s coefficient, in its arithmetic (float32 norms of each
  // gradient, the norm of those, max_norm / (norm + 1e-6) clamped to 1), for gradients that
  // may be bfloat16: the 8-bit optimizer multiplies by it in float32, as clip_grad_norm_'s
  // in-place multiply does, so stored bf16 gradients give exactly the float32 ones' step.
  float clip_coefficient() const {
    std::vector<at::Tensor> norms;  // in parameter order, stored ones by their float32 norm
    for (std::size_t i = 0; i < params.size(); ++i) {
      const StoredGradient* s = bf16_grads.empty() ? nullptr : &bf16_grads[i];
      if (s && s->grad.defined())
        norms.push_back(s->norm.defined() ? s->norm : s->grad.to(at::kFloat).norm(2));
      else if (params[i].grad().defined())
        norms.push_back(params[i].grad().to(at::kFloat).norm(2));
    }
    if (norms.empty()) return 1.0f;
    const at::Tensor total = norms.size() == 1 ? norms[0] : at::stack(norms).norm(2);
    return at::clamp(config.transfer.max_grad_norm / (total + 1e-6), c10::nullopt, 1.0).item<float>();
  }
  std::int64_t gradient_bytes = 0;  // of the last step, after backward
  // bf16 gradient storage (below): per parameter (of `params`; empty when off), its stored
  // gradient of this step; the accumulators carrying the hooks are kept alive here (the graph
  // holds them only weakly).
  std::vector<StoredGradient> bf16_grads;
  std::vector<GradAccumulator> accumulators;
  void hand_bf16_gradients_over() {  // after clipping: the stored ones become the parameters' .grad()
    for (std::size_t i = 0; i < bf16_grads.size(); ++i)
      if (bf16_grads[i].grad.defined()) params[i].mutable_grad() = bf16_grads[i].grad;
    for (auto& g : bf16_grads) g = StoredGradient{};
  }

  std::string training_dir() const { return options.concept_dir + "/training"; }
  std::string optimizer_file() const { return optimizer8 ? "optimizer.safetensors" : "optimizer.pt"; }
  void drop_gradients() {
    for (auto& p : params) p.mutable_grad().reset();
    for (auto& g : bf16_grads) g = StoredGradient{};  // a step that failed part-way may have left some
  }

  ConceptManifest manifest() {
    ConceptManifest m;
    m.tokens = tokens;
    m.hidden_size = text->token_embedding().size(1);
    m.base_model = base_model;
    m.base_model_folder = base_identity.folder;
    m.base_model_weights_hash = base_identity.weights_hash;
    m.training_steps = steps_done;
    m.seed = seed;
    m.dtype = dtype_label(compute);
    json loss = json::object();
    if (!history.empty()) {
      auto mean = [&](std::size_t from, std::size_t to) {
        double s = 0;
        for (std::size_t i = from; i < to; ++i) s += history[i];
        return s / double(to - from);
      };
      const std::size_t n = history.size(), k = std::min<std::size_t>(100, n);
      loss = {{"first", history.front()},
              {"last", history.back()},
              {"mean_first_100", mean(0, k)},
              {"mean_last_100", mean(n - k, n)}};
    }
    m.loss = loss;
    return m;
  }

  std::vector<at::Tensor> learned_rows() {
    std::vector<at::Tensor> rows;
    const auto table = text->token_embedding().detach().to(at::kCPU, at::kFloat);
    for (std::size_t i = 0; i < tokens.size(); ++i)
      rows.push_back(table[base_rows + static_cast<std::int64_t>(i)].clone());
    return rows;
  }
};

ConceptTrainer::ConceptTrainer(const MethodConfig& config, const TrainerOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.config = config;
  m.options = options;
  if (options.concept_dir.empty()) fail("texture learn: an output concept folder is required (-o)");
  const auto& tc = config.transfer;
  if (!(tc.learning_rate > 0) || !(tc.weight_decay >= 0) || !(tc.max_grad_norm > 0))
    fail("config: transfer.learning_rate and max_grad_norm must be positive, weight_decay non-negative");
  if (tc.train_batch_size != 1)
    fail("config: transfer.train_batch_size must be 1 (the paper's batch; others are not built)");
  init_torch_runtime();
  ensure_autocast_kernels();
  m.device = choose_device(options.device);
  m.compute = parse_dtype(options.dtype, m.device);

  std::optional<Concept> resumed;
  m.base_model = options.depth_model;
  m.seed = options.seed;
  if (options.resume) {
    resumed = load_concept(options.concept_dir);
    if (m.base_model.empty())
      m.base_model = resumed->manifest.base_model;
    else if (canonical_model(m.base_model) != canonical_model(resumed->manifest.base_model))
      fail_file(options.concept_dir + "/concept.json", "was learnt from '" + resumed->manifest.base_model +
                                                           "', not from --depth-model '" + options.depth_model + "'");
    m.seed = resumed->manifest.seed;  // the run's seed: the remaining steps draw what they would have
    m.steps_done = resumed->manifest.training_steps;
  }
  if (m.base_model.empty()) fail("texture learn: --depth-model is required");
  m.folder = ModelFolder::open(m.base_model, "", 5);
  m.base_identity = identify_model(m.base_model);  // recorded in concept.json for `paint --concept`
  m.tokenizer.emplace(ClipTokenizer::load(m.folder.tokenizer));
  m.mode = tokenizer_mode_of_folder(m.folder.tokenizer);
  m.text = load_clip_text(m.folder.text_encoder, at::kFloat, m.device);
  // The frozen VAE in the compute dtype under bf16 (diffusers' weight_dtype); fp16 keeps it in
  // float32 (SD's VAE can overflow in fp16).
  const c10::ScalarType frozen = m.compute == at::kBFloat16 ? at::kBFloat16 : at::kFloat;
  m.vae = load_vae(m.folder.vae, frozen, m.device);
  const SchedulerConfig sc = SchedulerConfig::load(m.folder.scheduler);
  if (sc.prediction_type != "epsilon" && sc.prediction_type != "v_prediction")
    fail_file(m.folder.scheduler + "/scheduler_config.json",
              "prediction_type '" + sc.prediction_type + "' is not supported");
  m.v_prediction = sc.prediction_type == "v_prediction";
  m.scheduler = make_scheduler(sc);
  m.base_rows = m.text->token_embedding().size(0);
  if (static_cast<std::int64_t>(m.tokenizer->vocab_size()) != m.base_rows)
    fail_file(m.folder.text_encoder + "/config.json", "the text encoder has " + std::to_string(m.base_rows) +
                                                          " token rows but the tokenizer " +
                                                          std::to_string(m.tokenizer->vocab_size()) + " tokens");
  m.base_table = m.text->token_embedding().detach().clone();

  if (resumed) {
    apply_concept_tokens(*resumed, *m.tokenizer, *m.text);
    m.tokens = resumed->manifest.tokens;
    m.unet = load_unet(resumed->unet_dir(), at::kFloat, m.device, 5);
  } else {
    const std::string& texture_token = tc.texture_token;
    const std::string init_word = tc.init_word;
    if (init_word.empty()) fail("config: transfer.init_word is empty");
    std::vector<at::Tensor> rows;
    for (const char* d : kConceptDirections) {
      if (!options.view_tokens) break;
      m.tokens.push_back({view_token_for(d), "view", d, d});
      rows.push_back(m.word_embedding(d));
    }
    for (const auto& t : m.tokens)
      if (t.token == texture_token) fail("config: transfer.texture_token '" + texture_token + "' is a view token");
    m.tokens.push_back({texture_token, "texture", "", init_word});
    rows.push_back(m.word_embedding(init_word));
    for (const auto& t : m.tokens) {
      const auto id = m.tokenizer->add_token(t.token);
      if (id != m.base_rows + static_cast<std::int64_t>(&t - m.tokens.data()))
        fail("token '" + t.token + "' is already known to the tokenizer");
    }
    m.text->add_token_rows(at::stack(rows));
    m.unet = load_unet(m.folder.unet, at::kFloat, m.device, 5);
  }
  if (m.unet->config().cross_attention_dim != m.text->token_embedding().size(1))
    fail_file(m.folder.unet + "/config.json", "cross_attention_dim does not match the text encoder's hidden size");

  // Frozen: the VAE and every text-encoder weight except the token table.
  m.vae->eval();
  for (auto& p : m.vae->parameters()) p.requires_grad_(false);
  m.text->eval();
  for (auto& p : m.text->parameters()) p.requires_grad_(false);
  m.text->token_embedding().requires_grad_(true);
  if (frozen != at::kFloat) {  // the text encoder's frozen body too; its token table trains in float32
    torch::NoGradGuard no_grad;
    for (auto& p : m.text->parameters())
      if (!p.is_same(m.text->token_embedding())) p.set_data(p.to(frozen));
  }
  m.unet->train();
  m.unet->set_gradient_checkpointing(options.gradient_checkpointing);
  m.params = m.unet->parameters();
  m.params.push_back(m.text->token_embedding());

  // A resumed concept continues with the optimizer it was started with (training/state.json;
  // concepts from before the choice existed are adamw's).
  const std::string state_path = m.training_dir() + "/state.json";
  if (resumed) {
    std::error_code ec;
    if (!fs::exists(state_path, ec))
      fail_file(m.training_dir(), "missing training state (state.json): the concept cannot be resumed");
    try {
      const json state = json::parse(read_file_text(state_path));
      if (state.value("steps", -1) != m.steps_done) fail_file(state_path, "step count differs from concept.json");
      m.history = state.at("losses").get<std::vector<float>>();
      m.loss_scale = state.value("loss_scale", m.loss_scale);
      m.good_steps = state.value("good_steps", 0);
      m.optimizer_kind = state.value("optimizer", std::string("adamw"));
    } catch (const json::exception& e) {
      fail_file(state_path, std::string("invalid: ") + e.what());
    }
    if (m.optimizer_kind != "adamw" && m.optimizer_kind != "adamw8bit")
      fail_file(state_path, "unknown optimizer '" + m.optimizer_kind + "'");
    resolve_optimizer(m.optimizer_kind, m.device);  // adamw8bit state cannot continue on CUDA
    if (tc.optimizer != "auto" && tc.optimizer != m.optimizer_kind && !options.quiet)
      std::fprintf(stderr, "learn: the concept was started with optimizer %s; it continues with it (transfer.optimizer %s not used)\n",
                   m.optimizer_kind.c_str(), tc.optimizer.c_str());
  } else {
    m.optimizer_kind = resolve_optimizer(tc.optimizer, m.device);
  }
  if (m.optimizer_kind == "adamw8bit") {
    training::BlockwiseAdamWOptions o;
    o.lr = tc.learning_rate;
    o.weight_decay = tc.weight_decay;
    m.optimizer8 = std::make_unique<training::BlockwiseAdamW>(m.params, o);
    // bf16 gradient storage: under bf16 autocast the gradient of a weight that a matrix product
    // or convolution used is computed in bf16 and only then widened to float32 (the backward of
    // autocast's cast), so keeping it in bf16 loses nothing and halves the 3.5 GB of UNet
    // gradients. Small parameters (norms; their gradients are float32 sums) keep float32.
    if (m.compute == at::kBFloat16 && options.bf16_gradients) {
      m.bf16_grads.resize(m.params.size());  // not resized again: the hooks point into it
      for (std::size_t i = 0; i + 1 < m.params.size(); ++i) {  // the UNet's (the last is the token table)
        if (m.params[i].numel() < o.min_8bit_size) continue;
        auto accumulator = torch::autograd::impl::grad_accumulator(m.params[i]);
        accumulator->add_post_hook(std::make_unique<MoveGradientToBf16>(m.params[i], &m.bf16_grads[i]));
        m.accumulators.push_back(std::move(accumulator));
      }
    }
  } else {
    m.optimizer = std::make_unique<torch::optim::AdamW>(
        m.params, torch::optim::AdamWOptions(tc.learning_rate).weight_decay(tc.weight_decay));
  }

  if (resumed) {
    const std::string optimizer_path = m.training_dir() + "/" + m.optimizer_file();
    std::error_code ec;
    if (!fs::exists(optimizer_path, ec))
      fail_file(m.training_dir(), "missing training state (" + m.optimizer_file() + "): the concept cannot be resumed");
    if (m.optimizer8) {
      m.optimizer8->load(optimizer_path);
    } else {
      try {
        torch::load(*m.optimizer, optimizer_path);
      } catch (const c10::Error& e) {
        fail_file(optimizer_path, "cannot read the optimizer state (" + std::string(e.what_without_backtrace()) + ")");
      }
    }
  }
}

ConceptTrainer::~ConceptTrainer() = default;

float ConceptTrainer::step(const TrainExample& example, std::int64_t step) {
  float value = 0;
  Impl& m = *impl_;
  m.drop_gradients();
  {
    AutocastCacheOff no_cache;
    const at::Tensor loss = m.compute_loss(example, step);
    value = loss.item<float>();
    if (!std::isfinite(value)) fail("training: the loss is not finite at step " + std::to_string(step));
    (m.compute == at::kHalf ? loss * m.loss_scale : loss).backward();
  }
  m.gradient_bytes = 0;
  for (const auto& p : m.params)
    if (p.grad().defined()) m.gradient_bytes += static_cast<std::int64_t>(p.grad().nbytes());
  for (const auto& g : m.bf16_grads)
    if (g.grad.defined()) m.gradient_bytes += static_cast<std::int64_t>(g.grad.nbytes());
  m.apply_gradients();
  // The gradients are dropped, not kept zeroed for the next step: between steps (and so while a
  // checkpoint is written) a full-size UNet's 3.5 GB of float32 gradients are not held. The
  // final save of a full-size `learn` was killed for memory on a 24 GB machine without this.
  m.drop_gradients();
  m.steps_done = step + 1;
  m.history.push_back(value);
  return value;
}

float ConceptTrainer::loss(const TrainExample& example, std::int64_t step) {
  torch::NoGradGuard no_grad;
  AutocastCacheOff no_cache;
  return impl_->compute_loss(example, step).item<float>();
}

TrainReport ConceptTrainer::train(const ExampleSource& source, std::int64_t total_steps) {
  Impl& m = *impl_;
  TrainReport report;
  Progress progress("learn", static_cast<long>(total_steps), m.options.quiet);
  double recent = 0;
  while (m.steps_done < total_steps && !interrupt_requested() && !(m.options.should_stop && m.options.should_stop())) {
    const std::int64_t k = m.steps_done;
    const float l = step(source(k), k);
    report.losses.push_back(l);
    if (m.options.on_step) m.options.on_step(m.steps_done, total_steps, l);
    const std::size_t n = std::min<std::size_t>(100, m.history.size());
    recent = 0;
    for (std::size_t i = m.history.size() - n; i < m.history.size(); ++i) recent += m.history[i];
    recent /= double(n);
    char detail[96];
    std::snprintf(detail, sizeof(detail), "loss %.4f (mean of last %zu: %.4f)", l, n, recent);
    progress.update(static_cast<long>(m.steps_done), detail);
    if (m.options.checkpoint_every > 0 && m.steps_done % m.options.checkpoint_every == 0 && m.steps_done < total_steps)
      save();
  }
  report.interrupted = m.steps_done < total_steps;
  save();
  progress.finish(report.interrupted ? "interrupted, saved at step " + std::to_string(m.steps_done)
                                     : "saved " + m.options.concept_dir);
  report.steps_done = m.steps_done;
  return report;
}

void ConceptTrainer::save() {
  Impl& m = *impl_;
  save_concept(m.options.concept_dir, m.manifest(), m.learned_rows(), *m.unet, [&](const std::string& staging) {
    fs::create_directories(staging + "/training");
    if (m.optimizer8)
      m.optimizer8->save(staging + "/training/" + m.optimizer_file());
    else
      torch::save(*m.optimizer, staging + "/training/" + m.optimizer_file());
    const json state{{"steps", m.steps_done},
                     {"optimizer", m.optimizer_kind},
                     {"losses", m.history},
                     {"loss_scale", m.loss_scale},
                     {"good_steps", m.good_steps},
                     {"gradient_checkpointing", m.options.gradient_checkpointing}};
    write_text_atomically(staging + "/training/state.json", state.dump() + "\n");
  });
}

std::int64_t ConceptTrainer::steps_done() const { return impl_->steps_done; }
std::int64_t ConceptTrainer::vae_downsample_factor() const { return impl_->vae->downsample_factor(); }
std::uint64_t ConceptTrainer::seed() const { return impl_->seed; }
const std::string& ConceptTrainer::optimizer() const { return impl_->optimizer_kind; }
std::int64_t ConceptTrainer::last_gradient_bytes() const { return impl_->gradient_bytes; }
std::vector<std::string> ConceptTrainer::tokens() const {
  std::vector<std::string> out;
  for (const auto& t : impl_->tokens) out.push_back(t.token);
  return out;
}
std::int64_t ConceptTrainer::first_new_token_id() const { return impl_->base_rows; }
std::string ConceptTrainer::prompt(const std::string& direction) const { return impl_->prompt(direction); }
CLIPTextModelImpl& ConceptTrainer::text_encoder() { return *impl_->text; }
UNet2DConditionModelImpl& ConceptTrainer::unet() { return *impl_->unet; }
at::Tensor ConceptTrainer::encode_prompt(const std::string& text) {
  torch::NoGradGuard no_grad;
  return impl_->encode(text);
}

}  // namespace texture
