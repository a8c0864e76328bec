// The concept trainer on the tiny depth model: training lowers the loss, only the new token
// rows of the embedding table change, the saved concept reloads to the same outputs, and a
// resumed run ends exactly where an uninterrupted one does.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <ATen/ATen.h>
#include <torch/utils.h>

#include "core/error.h"
#include "nn/diffusion/clip_text.h"
#include "nn/diffusion/concept.h"
#include "models/model_folder.h"
#include "models/tokenizer.h"
#include "nn/diffusion/torch_compat.h"
#include "nn/diffusion/unet.h"
#include "pipeline/pipeline_fixtures.h"
#include "nn/training/trainer.h"

namespace texture {
namespace {
namespace fs = std::filesystem;
using namespace texture::diffusion;
using namespace texture::models;

std::string depth_model() { return (test::tiny_models_dir() / "depth").string(); }

// Four fixed 64 px examples (8x8 latents with the tiny VAE): smooth colour patterns and a
// depth ramp, one per direction.
std::vector<TrainExample> tiny_examples() {
  std::vector<TrainExample> out;
  const char* dirs[] = {"front", "left", "back", "overhead"};
  for (int e = 0; e < 4; ++e) {
    TrainExample ex{Image(64, 64, 3), Image(8, 8, 1), dirs[e]};
    for (int y = 0; y < 64; ++y)
      for (int x = 0; x < 64; ++x)
        for (int c = 0; c < 3; ++c)
          ex.image.at(x, y, c) = 0.5f + 0.4f * std::sin(0.2f * float(x + e * 7) * float(c + 1) + 0.1f * float(y));
    for (int y = 0; y < 8; ++y)
      for (int x = 0; x < 8; ++x) ex.depth.at(x, y) = -1.f + 2.f * float(x + y) / 14.f;
    out.push_back(std::move(ex));
  }
  return out;
}

// The reference lr (5e-6) moves a random tiny model too little to measure in 50 steps.
MethodConfig fast_training_config() {
  MethodConfig c;
  c.transfer.learning_rate = 1e-3f;
  c.transfer.init_word = "cat";
  return c;
}

TrainerOptions options_for(const fs::path& dir) {
  TrainerOptions o;
  o.depth_model = depth_model();
  o.concept_dir = dir.string();
  o.seed = 7;
  o.quiet = true;
  o.checkpoint_every = 0;
  return o;
}

TrainerOptions bf16_options_for(const std::string& name, bool checkpointing) {
  auto o = options_for(test::temp_dir(name) / "concept");
  o.dtype = "bf16";
  o.gradient_checkpointing = checkpointing;
  return o;
}

float mean_eval_loss(ConceptTrainer& t, const std::vector<TrainExample>& examples) {
  double s = 0;
  int n = 0;
  for (std::size_t i = 0; i < examples.size(); ++i)
    for (int k = 0; k < 4; ++k, ++n) s += t.loss(examples[i], 100000 + 10 * static_cast<std::int64_t>(i) + k);
  return static_cast<float>(s / n);
}

TEST(ConceptTrainer, LowersTheLossChangesOnlyNewRowsAndReloads) {
  const auto dir = test::temp_dir("trainer_learn") / "concept";
  const auto examples = tiny_examples();
  ConceptTrainer trainer(fast_training_config(), options_for(dir));
  ASSERT_EQ(trainer.tokens().size(), 7u);
  EXPECT_EQ(trainer.tokens()[0], "<front>");
  EXPECT_EQ(trainer.tokens()[6], "<S_texture>");
  EXPECT_EQ(trainer.prompt("left"), "a <left> photo of a <S_texture>");
  const auto base = trainer.first_new_token_id();
  const at::Tensor table0 = trainer.text_encoder().token_embedding().detach().clone();
  auto stock = load_clip_text(ModelFolder::open(depth_model()).text_encoder, at::kFloat, at::kCPU);
  ASSERT_EQ(table0.size(0), stock->token_embedding().size(0) + 7);

  const float before = mean_eval_loss(trainer, examples);
  const TrainReport r = trainer.train([&](std::int64_t k) { return examples[static_cast<std::size_t>(k % 4)]; }, 50);
  EXPECT_EQ(r.steps_done, 50);
  EXPECT_EQ(r.losses.size(), 50u);
  EXPECT_FALSE(r.interrupted);
  const float after = mean_eval_loss(trainer, examples);
  EXPECT_LT(after, 0.9f * before) << "before " << before << ", after " << after;

  const at::Tensor table = trainer.text_encoder().token_embedding().detach();
  EXPECT_TRUE(at::equal(table.narrow(0, 0, base), stock->token_embedding().detach()));  // bit-identical
  // The new rows train (those of <right> and <bottom>, absent from the examples, only decay).
  for (int i = 0; i < 7; ++i)
    EXPECT_FALSE(at::equal(table[base + i], table0[base + i])) << trainer.tokens()[static_cast<std::size_t>(i)];
  const float used_change = (table[base] - table0[base]).abs().max().item<float>();
  const float unused_change = (table[base + 3] - table0[base + 3]).abs().max().item<float>();
  EXPECT_GT(used_change, 10 * unused_change);

  // The saved concept gives the same text embeddings and the same UNet output.
  const Concept learned = load_concept(dir.string());
  EXPECT_EQ(learned.manifest.training_steps, 50);
  EXPECT_TRUE(learned.manifest.loss.contains("mean_last_100"));
  auto tok = ClipTokenizer::load(ModelFolder::open(depth_model()).tokenizer);
  auto te = load_clip_text(ModelFolder::open(depth_model()).text_encoder, at::kFloat, at::kCPU);
  apply_concept_tokens(learned, tok, *te);
  EXPECT_TRUE(at::equal(te->token_embedding(), table));
  const std::string prompt = trainer.prompt("back");
  torch::NoGradGuard no_grad;
  const auto ids = at::tensor(tok.tokenize_padded(prompt, TokenizerMode::HfSd2), at::kLong).unsqueeze(0);
  const at::Tensor text_reloaded = te->forward(ids);
  const at::Tensor text_trained = trainer.encode_prompt(prompt);
  EXPECT_TRUE(at::equal(text_reloaded, text_trained));
  auto unet = load_unet(learned.unet_dir(), at::kFloat, at::kCPU, 5);
  at::manual_seed(3);
  const auto x = at::randn({1, 5, 8, 8});
  const auto t = at::tensor({500}, at::kLong);
  trainer.unet().eval();
  EXPECT_TRUE(at::equal(unet->forward(x, t, text_trained), trainer.unet().forward(x, t, text_trained)));
  // And not the stock UNet's output: the UNet trained too (DreamBooth).
  auto stock_unet = load_unet(ModelFolder::open(depth_model()).unet, at::kFloat, at::kCPU, 5);
  EXPECT_FALSE(at::allclose(stock_unet->forward(x, t, text_trained), unet->forward(x, t, text_trained)));
}

TEST(ConceptTrainer, ResumeEqualsUninterrupted) {
  const auto examples = tiny_examples();
  const auto source = [&](std::int64_t k) { return examples[static_cast<std::size_t>((k * 3) % 4)]; };
  const auto root = test::temp_dir("trainer_resume");
  {
    ConceptTrainer whole(fast_training_config(), options_for(root / "whole"));
    whole.train(source, 6);
  }
  {
    ConceptTrainer first(fast_training_config(), options_for(root / "split"));
    EXPECT_EQ(first.train(source, 3).steps_done, 3);
  }
  auto o = options_for(root / "split");
  o.resume = true;
  o.depth_model = "";  // taken from the concept
  o.seed = 12345;      // ignored: the concept's seed continues
  ConceptTrainer second(fast_training_config(), o);
  EXPECT_EQ(second.steps_done(), 3);
  EXPECT_EQ(second.train(source, 6).losses.size(), 3u);

  const Concept a = load_concept((root / "whole").string()), b = load_concept((root / "split").string());
  EXPECT_EQ(b.manifest.training_steps, 6);
  ASSERT_EQ(a.embeddings.size(), b.embeddings.size());
  for (std::size_t i = 0; i < a.embeddings.size(); ++i)
    EXPECT_TRUE(at::equal(a.embeddings[i], b.embeddings[i])) << a.manifest.tokens[i].token;
  auto ua = load_unet(a.unet_dir(), at::kFloat, at::kCPU, 5), ub = load_unet(b.unet_dir(), at::kFloat, at::kCPU, 5);
  const auto pa = ua->named_parameters(), pb = ub->named_parameters();
  for (const auto& p : pa) EXPECT_TRUE(at::equal(p.value(), pb[p.key()])) << p.key();
  EXPECT_EQ(a.manifest.loss, b.manifest.loss);
  // On the CPU the default optimizer is the 8-bit one, and its state is what was resumed.
  EXPECT_EQ(second.optimizer(), "adamw8bit");
  EXPECT_TRUE(fs::exists(root / "split" / "training" / "optimizer.safetensors"));
  EXPECT_FALSE(fs::exists(root / "split" / "training" / "optimizer.pt"));
}

// transfer.optimizer adamw: torch's AdamW (the reference's), its state in optimizer.pt; a
// resumed concept keeps the optimizer it was started with, whatever the config says now.
TEST(ConceptTrainer, ReferenceAdamWResumesAndKeepsItsOptimizer) {
  const auto examples = tiny_examples();
  const auto source = [&](std::int64_t k) { return examples[static_cast<std::size_t>(k % 4)]; };
  MethodConfig reference = fast_training_config();
  reference.transfer.optimizer = "adamw";
  const auto root = test::temp_dir("trainer_adamw");
  {
    ConceptTrainer whole(reference, options_for(root / "whole"));
    EXPECT_EQ(whole.optimizer(), "adamw");
    whole.train(source, 4);
  }
  {
    ConceptTrainer eight(fast_training_config(), options_for(root / "eight"));
    eight.train(source, 4);
  }
  {
    ConceptTrainer first(reference, options_for(root / "split"));
    first.train(source, 2);
  }
  EXPECT_TRUE(fs::exists(root / "split" / "training" / "optimizer.pt"));
  auto o = options_for(root / "split");
  o.resume = true;
  ConceptTrainer second(fast_training_config(), o);  // config says auto: the concept's adamw wins
  EXPECT_EQ(second.optimizer(), "adamw");
  second.train(source, 4);
  const Concept a = load_concept((root / "whole").string()), b = load_concept((root / "split").string());
  for (std::size_t i = 0; i < a.embeddings.size(); ++i)
    EXPECT_TRUE(at::equal(a.embeddings[i], b.embeddings[i])) << a.manifest.tokens[i].token;
  auto ua = load_unet(a.unet_dir(), at::kFloat, at::kCPU, 5), ub = load_unet(b.unet_dir(), at::kFloat, at::kCPU, 5);
  for (const auto& p : ua->named_parameters()) EXPECT_TRUE(at::equal(p.value(), ub->named_parameters()[p.key()])) << p.key();
  // 8-bit moments: near, not equal to, float32 AdamW's steps (13% of the movement after these 4
  // steps of the tiny model; elements with tiny gradients in a block of large ones take the
  // rounding, as in bitsandbytes).
  const Concept e = load_concept((root / "eight").string());
  auto ue = load_unet(e.unet_dir(), at::kFloat, at::kCPU, 5);
  auto u0 = load_unet(ModelFolder::open(depth_model()).unet, at::kFloat, at::kCPU, 5);
  double moved = 0, apart = 0;
  for (const auto& p : ua->named_parameters()) {
    moved += (p.value() - u0->named_parameters()[p.key()]).pow(2).sum().item<double>();
    apart += (p.value() - ue->named_parameters()[p.key()]).pow(2).sum().item<double>();
  }
  EXPECT_GT(apart, 0.0);
  EXPECT_LT(std::sqrt(apart), 0.25 * std::sqrt(moved)) << "8-bit vs float32 " << std::sqrt(apart) << ", moved " << std::sqrt(moved);
  MethodConfig bad = fast_training_config();
  bad.transfer.optimizer = "sgd";
  EXPECT_THROW(ConceptTrainer(bad, options_for(root / "bad")), Error);
}

// With gradient checkpointing in bf16, every step computes with the weights as they are: the
// loss a step reports equals the evaluation loss of the same example and draws just before
// it. (The autocast weight cache once broke this: the backward's recomputation left bf16
// copies of the weights in the cache, and the next forward read them after the optimizer had
// changed the weights: losses 5% off on the tiny model.)
TEST(ConceptTrainer, CheckpointedBf16StepsUseTheUpdatedWeights) {
  const auto examples = tiny_examples();
  ConceptTrainer trainer(fast_training_config(), bf16_options_for("trainer_ckpt_cache", true));
  for (int k = 0; k < 4; ++k) {
    const auto& ex = examples[static_cast<std::size_t>(k)];
    const float evaluated = trainer.loss(ex, k);
    const float stepped = trainer.step(ex, k);
    EXPECT_NEAR(stepped, evaluated, 1e-4f * std::abs(evaluated)) << "step " << k;
  }
}

// bf16 training with the 8-bit optimizer keeps the UNet's gradients in bfloat16: half the
// memory, and the same steps bit for bit as float32 gradients (autocast computed them in bf16).
TEST(ConceptTrainer, Bf16GradientStorageIsLossless) {
  const auto examples = tiny_examples();
  std::vector<std::vector<float>> losses;
  std::vector<std::vector<at::Tensor>> weights;
  std::vector<std::int64_t> bytes;
  for (const bool bf16_gradients : {false, true}) {
    auto o = bf16_options_for(bf16_gradients ? "trainer_bf16g_on" : "trainer_bf16g_off", false);
    o.bf16_gradients = bf16_gradients;
    ConceptTrainer trainer(fast_training_config(), o);
    ASSERT_EQ(trainer.optimizer(), "adamw8bit");
    std::vector<float> l;
    for (int k = 0; k < 3; ++k) l.push_back(trainer.step(examples[static_cast<std::size_t>(k)], k));
    losses.push_back(l);
    bytes.push_back(trainer.last_gradient_bytes());
    std::vector<at::Tensor> w;
    for (const auto& p : trainer.unet().parameters()) w.push_back(p.detach().clone());
    weights.push_back(w);
  }
  EXPECT_EQ(losses[0], losses[1]);
  for (std::size_t i = 0; i < weights[0].size(); ++i) EXPECT_TRUE(at::equal(weights[0][i], weights[1][i])) << i;
  std::int64_t unet_bytes = 0;
  for (const auto& w : weights[0]) unet_bytes += static_cast<std::int64_t>(w.nbytes());
  EXPECT_GE(bytes[0], unet_bytes);           // float32: every UNet gradient, 4 bytes each
  EXPECT_LT(bytes[1], bytes[0] * 3 / 4);     // bf16: most of them in 2 bytes
}

TEST(ConceptTrainer, Bf16AutocastTrainsWithFp32MasterWeights) {
  const auto examples = tiny_examples();
  auto o = options_for(test::temp_dir("trainer_bf16") / "concept");
  o.dtype = "bf16";
  o.gradient_checkpointing = true;
  ConceptTrainer trainer(fast_training_config(), o);
  const float bf16_loss = trainer.step(examples[0], 0);
  EXPECT_TRUE(std::isfinite(trainer.step(examples[1], 1)));
  for (const auto& p : trainer.unet().parameters()) ASSERT_EQ(p.scalar_type(), at::kFloat);
  EXPECT_EQ(trainer.text_encoder().token_embedding().scalar_type(), at::kFloat);
  // The frozen text-encoder body is stored in bf16 (diffusers' weight_dtype); the table trains in float32.
  int bf16_params = 0;
  for (const auto& p : trainer.text_encoder().parameters())
    if (!p.is_same(trainer.text_encoder().token_embedding())) bf16_params += p.scalar_type() == at::kBFloat16;
  EXPECT_EQ(bf16_params, static_cast<int>(trainer.text_encoder().parameters().size()) - 1);
  EXPECT_FALSE(diffusion::autocast_enabled());  // restored after the step
  // The same first step in fp32 (same seed, same model, same example): bf16 arithmetic gives a
  // loss that differs from it, but only by bf16 rounding. If --dtype were ignored, the two
  // losses would be equal.
  auto o32 = options_for(test::temp_dir("trainer_bf16_ref") / "concept");
  o32.gradient_checkpointing = true;
  ConceptTrainer reference(fast_training_config(), o32);
  const float fp32_loss = reference.step(examples[0], 0);
  ASSERT_TRUE(std::isfinite(bf16_loss));
  EXPECT_NE(bf16_loss, fp32_loss);
  EXPECT_NEAR(bf16_loss, fp32_loss, 5e-2f * std::abs(fp32_loss)) << "bf16 " << bf16_loss << " vs fp32 " << fp32_loss;
}

TEST(ConceptTrainer, BadInputsAreErrors) {
  const auto root = test::temp_dir("trainer_errors");
  auto o = options_for(root / "c");
  o.depth_model = (test::tiny_models_dir() / "inpaint").string();
  EXPECT_THROW(ConceptTrainer(fast_training_config(), o), Error);  // not a depth model
  o = options_for(root / "missing");
  o.resume = true;
  EXPECT_THROW(ConceptTrainer(fast_training_config(), o), Error);  // nothing to resume
  ConceptTrainer trainer(fast_training_config(), options_for(root / "ok"));
  auto ex = tiny_examples()[0];
  ex.depth = Image(4, 4, 1);
  EXPECT_THROW(trainer.step(ex, 0), Error);
  ex = tiny_examples()[0];
  ex.direction = "sideways";
  EXPECT_THROW(trainer.step(ex, 0), Error);
  ex = tiny_examples()[0];
  ex.image = Image(60, 60, 3);
  EXPECT_THROW(trainer.step(ex, 0), Error);
}

// Unlabelled photos: only the texture token is learnt, the prompt has no view token, and the
// saved concept records just that token (paint then uses the plain direction word for <D_v>).
TEST(ConceptTrainer, PhotosWithoutDirectionsLearnTheTextureTokenOnly) {
  const auto dir = test::temp_dir("trainer_photos") / "concept";
  auto o = options_for(dir);
  o.view_tokens = false;
  ConceptTrainer trainer(fast_training_config(), o);
  ASSERT_EQ(trainer.tokens(), std::vector<std::string>{"<S_texture>"});
  EXPECT_EQ(trainer.prompt(""), "a photo of a <S_texture>");
  EXPECT_THROW(trainer.prompt("front"), Error);  // no view token to put there
  auto ex = tiny_examples()[0];
  ex.direction = "";
  const at::Tensor before = trainer.text_encoder().token_embedding().detach().clone();
  trainer.step(ex, 0);
  trainer.step(ex, 1);
  const at::Tensor after = trainer.text_encoder().token_embedding().detach();
  const std::int64_t id = trainer.first_new_token_id();
  EXPECT_EQ(after.size(0), id + 1);
  EXPECT_TRUE(at::equal(before.narrow(0, 0, id), after.narrow(0, 0, id)));
  EXPECT_FALSE(at::equal(before[id], after[id]));  // the texture row learnt
  ex.direction = "front";
  EXPECT_THROW(trainer.step(ex, 2), Error);
  trainer.save();
  const Concept c = load_concept(dir.string());
  ASSERT_EQ(c.manifest.tokens.size(), 1u);
  EXPECT_EQ(c.manifest.tokens[0].role, "texture");
  EXPECT_EQ(c.manifest.view_token("front"), nullptr);
  EXPECT_EQ(c.manifest.training_steps, 2);
}

}  // namespace
}  // namespace texture
