// Added tokens (tokenizer), growing the token table (CLIP), concept folders (write, read,
// validate, apply) and gradient checkpointing (same gradients as plain autograd).
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>

#include <ATen/ATen.h>
#include <ATen/autocast_mode.h>
#include <nlohmann/json.hpp>
#include <torch/csrc/autograd/autograd.h>
#include <torch/utils.h>

#include "core/error.h"
#include "nn/diffusion/autocast_kernels.h"
#include "nn/diffusion/checkpointing.h"
#include "nn/diffusion/clip_text.h"
#include "nn/diffusion/concept.h"
#include "nn/diffusion/runtime.h"
#include "nn/diffusion/tiny_model.h"
#include "models/tokenizer.h"
#include "nn/diffusion/torch_compat.h"
#include "nn/diffusion/unet.h"
#include "io/safetensors.h"
#include "support/test_support.h"

namespace texture::diffusion {
namespace {
using namespace texture::models;
namespace fs = std::filesystem;
using json = nlohmann::json;

ClipTokenizer tiny_tokenizer() {
  static const fs::path dir = [] {
    auto d = test::temp_dir("concept_tokenizer");
    write_tokenizer_folder(d.string(), tiny_vocabulary());
    return d;
  }();
  return ClipTokenizer::load(dir.string());
}

TEST(AddedTokens, MatchedWholeBeforeBpeInEveryMode) {
  auto tok = tiny_tokenizer();
  const auto base = tok.vocab_size();
  const auto plain = tok.encode("a <front> photo", TokenizerMode::HfSd2);
  const auto front = tok.add_token("<front>");
  const auto tex = tok.add_token("<S_texture>");
  EXPECT_EQ(front, static_cast<std::int64_t>(base));
  EXPECT_EQ(tex, static_cast<std::int64_t>(base + 1));
  EXPECT_EQ(tok.vocab_size(), base + 2);
  EXPECT_EQ(tok.add_token("<FRONT>"), front);  // the same token again (case-insensitive)
  const auto a = tok.encode("a", TokenizerMode::HfSd2), photo = tok.encode("photo", TokenizerMode::HfSd2);
  for (auto mode : {TokenizerMode::HfSd2, TokenizerMode::HfSd1, TokenizerMode::OpenAI}) {
    std::vector<std::int64_t> expected = tok.encode("a", mode);
    expected.push_back(front);
    const auto p = tok.encode("photo", mode);
    expected.insert(expected.end(), p.begin(), p.end());
    EXPECT_EQ(tok.encode("a <front> photo", mode), expected);
    EXPECT_EQ(tok.encode("A <Front> PHOTO", mode), expected);  // case-insensitive, as the text is lower-cased
    EXPECT_EQ(tok.encode("a<front>photo", mode), expected);    // no spaces needed
  }
  // Before adding, "<front>" was several BPE tokens, none of them the new id.
  EXPECT_GT(plain.size(), a.size() + photo.size() + 1);
  const auto texture_ids = tok.encode("of a <s_texture>", TokenizerMode::HfSd2);
  EXPECT_EQ(texture_ids.back(), tex);
  const auto padded = tok.tokenize_padded("a <front> photo", TokenizerMode::HfSd2);
  EXPECT_EQ(padded[0], tok.start_id());
  EXPECT_EQ(padded[1 + a.size()], front);
}

TEST(AddedTokens, RejectsTokensTheVocabularyHasOrThatAreEmpty) {
  auto tok = tiny_tokenizer();
  EXPECT_THROW(tok.add_token(""), Error);
  EXPECT_THROW(tok.add_token("a b"), Error);
  EXPECT_THROW(tok.add_token("a"), Error);  // "a</w>" is a BPE token already
}

TEST(ClipTokenRows, GrowTheTableAndKeepTheOldRows) {
  init_torch_runtime();
  auto te = random_text_encoder(random_text_config(false, 515), at::kFloat, 3);
  const auto before = te->token_embedding().detach().clone();
  const auto H = before.size(1);
  const auto rows = at::randn({2, H});
  te->add_token_rows(rows);
  EXPECT_EQ(te->config().vocab_size, before.size(0) + 2);
  ASSERT_EQ(te->token_embedding().size(0), before.size(0) + 2);
  EXPECT_TRUE(at::equal(te->token_embedding().narrow(0, 0, before.size(0)), before));
  EXPECT_TRUE(at::equal(te->token_embedding().narrow(0, before.size(0), 2), rows));
  // The grown table is the registered parameter: the new ids run.
  bool found = false;
  for (const auto& p : te->named_parameters())
    if (p.key() == "text_model.embeddings.token_embedding.weight") found = p.value().size(0) == before.size(0) + 2;
  EXPECT_TRUE(found);
  torch::NoGradGuard no_grad;
  const auto ids = at::tensor(std::vector<std::int64_t>{0, before.size(0) + 1}, at::kLong).view({1, 2});
  EXPECT_NO_THROW(te->forward(ids));
  EXPECT_THROW(te->add_token_rows(at::randn({1, H + 1})), Error);
  EXPECT_THROW(te->add_token_rows(at::full({1, H}, NAN)), Error);
}

// A concept folder written from random tiny parts.
struct TinyConcept {
  fs::path dir;
  ConceptManifest manifest;
  std::vector<at::Tensor> embeddings;
  UNet2DConditionModel unet{nullptr};
};

TinyConcept write_tiny_concept(const std::string& name) {
  init_torch_runtime();
  TinyConcept c;
  c.dir = test::temp_dir(name) / "concept";
  c.unet = random_unet(random_unet_config(ModelKind::Depth, false), at::kFloat, 5);
  const auto H = c.unet->config().cross_attention_dim;
  for (const char* d : {"front", "left", "back", "right", "overhead", "bottom"})
    c.manifest.tokens.push_back({view_token_for(d), "view", d, d});
  c.manifest.tokens.push_back({"<S_texture>", "texture", "", "texture"});
  c.manifest.hidden_size = H;
  c.manifest.base_model = "tiny";
  c.manifest.training_steps = 3;
  for (std::size_t i = 0; i < c.manifest.tokens.size(); ++i) c.embeddings.push_back(at::randn({H}));
  save_concept(c.dir.string(), c.manifest, c.embeddings, *c.unet);
  return c;
}

TEST(Concept, RoundTripsAndAppliesToTokenizerAndTextEncoder) {
  const auto c = write_tiny_concept("concept_roundtrip");
  for (const char* f : {"concept.json", "learned_embeds.safetensors", "unet/config.json",
                        "unet/diffusion_pytorch_model.safetensors"})
    EXPECT_TRUE(fs::is_regular_file(c.dir / f)) << f;
  EXPECT_FALSE(fs::exists(c.dir.string() + ".tmp-" + std::to_string(::getpid())));
  const Concept loaded = load_concept(c.dir.string());
  ASSERT_EQ(loaded.manifest.tokens.size(), 7u);
  EXPECT_EQ(loaded.manifest.training_steps, 3);
  ASSERT_NE(loaded.manifest.view_token("back"), nullptr);
  EXPECT_EQ(loaded.manifest.view_token("back")->token, "<back>");
  EXPECT_EQ(loaded.manifest.texture_token()->token, "<S_texture>");
  for (std::size_t i = 0; i < 7; ++i) EXPECT_TRUE(at::equal(loaded.embeddings[i], c.embeddings[i]));

  // The UNet reloads bit-identically (F32).
  auto unet = load_unet(loaded.unet_dir(), at::kFloat, at::kCPU, 5);
  const auto a = c.unet->named_parameters(), b = unet->named_parameters();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(at::equal(a[i].value(), b[a[i].key()])) << a[i].key();

  auto tok = tiny_tokenizer();
  auto te = random_text_encoder(random_text_config(false, static_cast<std::int64_t>(tok.vocab_size())), at::kFloat, 1);
  const auto base = te->token_embedding().size(0);
  apply_concept_tokens(loaded, tok, *te);
  EXPECT_EQ(te->token_embedding().size(0), base + 7);
  const auto ids = tok.encode("a <left> photo of a <S_texture>", TokenizerMode::HfSd2);
  EXPECT_NE(std::find(ids.begin(), ids.end(), base + 1), ids.end());
  EXPECT_EQ(ids.back(), base + 6);
  EXPECT_TRUE(at::equal(te->token_embedding()[base + 6], c.embeddings[6]));
  // Applying twice would add the tokens again: refused.
  EXPECT_THROW(apply_concept_tokens(loaded, tok, *te), Error);

  // Saving again replaces the folder as a whole.
  auto m2 = c.manifest;
  m2.training_steps = 9;
  save_concept(c.dir.string(), m2, c.embeddings, *c.unet);
  EXPECT_EQ(load_concept(c.dir.string()).manifest.training_steps, 9);

  // A save that fails part-way (a full disk; here the training-state writer throws) leaves
  // the concept as it was and no staging folder behind.
  auto m3 = c.manifest;
  m3.training_steps = 12;
  EXPECT_THROW(save_concept(c.dir.string(), m3, c.embeddings, *c.unet,
                            [](const std::string&) { fail("write failed (disk full?)"); }),
               Error);
  EXPECT_EQ(load_concept(c.dir.string()).manifest.training_steps, 9);
  EXPECT_FALSE(fs::exists(c.dir.string() + ".tmp-" + std::to_string(::getpid())));
}

void expect_error(const std::function<void()>& f, const std::string& fragment) {
  try {
    f();
    ADD_FAILURE() << "no Error, expected one containing '" << fragment << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
  }
}

void edit_manifest(const fs::path& dir, const std::function<void(json&)>& edit) {
  json j = json::parse(std::ifstream(dir / "concept.json"));
  edit(j);
  std::ofstream(dir / "concept.json") << j.dump();
}

TEST(Concept, BadFoldersAreOneLineErrors) {
  const auto c = write_tiny_concept("concept_bad");
  const auto fresh = [&](const std::string& name) {
    const auto d = test::temp_dir("concept_bad_" + name) / "c";
    fs::copy(c.dir, d, fs::copy_options::recursive);
    return d;
  };
  expect_error([&] { load_concept((c.dir / "nope").string()); }, "not a folder");
  {
    const auto d = fresh("nomanifest");
    fs::remove(d / "concept.json");
    expect_error([&] { load_concept(d.string()); }, "concept.json: missing");
  }
  {
    const auto d = fresh("format");
    edit_manifest(d, [](json& j) { j["format"] = "something"; });
    expect_error([&] { load_concept(d.string()); }, "format");
  }
  {
    const auto d = fresh("version");
    edit_manifest(d, [](json& j) { j["version"] = 99; });
    expect_error([&] { load_concept(d.string()); }, "version 99");
  }
  {
    const auto d = fresh("dup");
    edit_manifest(d, [](json& j) { j["tokens"][1]["token"] = "<front>"; });
    expect_error([&] { load_concept(d.string()); }, "listed twice");
  }
  {
    const auto d = fresh("noembeds");
    fs::remove(d / "learned_embeds.safetensors");
    expect_error([&] { load_concept(d.string()); }, "learned_embeds.safetensors: missing");
  }
  {
    const auto d = fresh("extra_token");
    edit_manifest(d, [](json& j) { j["tokens"].push_back({{"token", "<new>"}, {"role", "texture"}}); });
    expect_error([&] { load_concept(d.string()); }, "no embedding for token '<new>'");
  }
  {
    const auto d = fresh("hidden");
    edit_manifest(d, [](json& j) { j["hidden_size"] = 7; });
    expect_error([&] { load_concept(d.string()); }, "shape [7]");
  }
  {
    const auto d = fresh("truncated");
    fs::resize_file(d / "learned_embeds.safetensors", 20);
    expect_error([&] { load_concept(d.string()); }, "learned_embeds.safetensors");
  }
  {
    const auto d = fresh("in_channels");
    json u = json::parse(std::ifstream(d / "unet/config.json"));
    u["in_channels"] = 9;
    std::ofstream(d / "unet/config.json") << u.dump();
    expect_error([&] { load_concept(d.string()); }, "in_channels is 9");
  }
  {
    const auto d = fresh("nounet");
    fs::remove(d / "unet/diffusion_pytorch_model.safetensors");
    expect_error([&] { load_concept(d.string()); }, "unet");
  }
  {  // A text encoder of another width.
    const Concept loaded = load_concept(c.dir.string());
    auto tok = tiny_tokenizer();
    auto cfg = random_text_config(false, static_cast<std::int64_t>(tok.vocab_size()));
    cfg.hidden_size = 16;
    cfg.num_attention_heads = 2;
    cfg.intermediate_size = 32;
    auto te = random_text_encoder(cfg, at::kFloat, 1);
    expect_error([&] { apply_concept_tokens(loaded, tok, *te); }, "hidden size is 16");
  }
  {  // Writing over a folder that is not a concept is refused, and leaves it alone.
    const auto d = test::temp_dir("concept_bad_notconcept");
    std::ofstream(d / "precious.txt") << "x";
    expect_error([&] { save_concept(d.string(), c.manifest, c.embeddings, *c.unet); }, "refusing");
    EXPECT_TRUE(fs::exists(d / "precious.txt"));
  }
}

TEST(ViewTokenPrompt, PlaceholderIsReplacedEverywhere) {
  std::string p = "a <D_v> photo of a <S_texture>";
  EXPECT_TRUE(substitute_view_token(p, "<back>"));
  EXPECT_EQ(p, "a <back> photo of a <S_texture>");
  std::string q = "a teapot";
  EXPECT_FALSE(substitute_view_token(q, "<back>"));
  EXPECT_EQ(q, "a teapot");
}

// Loss of the tiny depth UNet on fixed inputs, and the gradients of every parameter and of
// the inputs.
struct Grads {
  at::Tensor loss, sample_grad, context_grad;
  std::map<std::string, at::Tensor> params;
};

// Autocast covers the forward only and is off again before loss.backward(), as in the trainer:
// a checkpointed recomputation then runs in bf16 only if checkpointing restores the forward's
// autocast state itself.
Grads unet_grads(UNet2DConditionModel& unet, bool checkpointing, bool bf16) {
  unet->train();
  unet->set_gradient_checkpointing(checkpointing);
  for (auto& p : unet->parameters()) p.mutable_grad() = at::Tensor();
  at::manual_seed(11);
  auto sample = at::randn({1, 5, 16, 16}).requires_grad_(true);
  auto context = at::randn({1, 7, unet->config().cross_attention_dim}).requires_grad_(true);
  auto target = at::randn({1, 4, 16, 16});
  at::Tensor loss;
  {
    AutocastScope autocast(c10::Device(c10::kCPU), bf16 ? at::kBFloat16 : at::kFloat);
    loss = at::mse_loss(unet->forward(sample, at::tensor({321}, at::kLong), context).to(at::kFloat), target);
  }
  EXPECT_FALSE(autocast_enabled());
  loss.backward();
  Grads g{loss.detach(), sample.grad().clone(), context.grad().clone(), {}};
  for (const auto& p : unet->named_parameters()) g.params[p.key()] = p.value().grad().defined() ? p.value().grad().clone() : at::Tensor();
  return g;
}

float max_abs(const at::Tensor& t) { return t.abs().max().item<float>(); }

TEST(GradientCheckpointing, UNetGradientsMatchPlainAutograd) {
  init_torch_runtime();
  auto unet = random_unet(random_unet_config(ModelKind::Depth, false), at::kFloat, 2);
  const auto before_plain = checkpoint_recomputation_count();
  const Grads plain = unet_grads(unet, false, false);
  EXPECT_EQ(checkpoint_recomputation_count(), before_plain);  // plain autograd recomputes nothing
  const auto before_ckpt = checkpoint_recomputation_count();
  const Grads ckpt = unet_grads(unet, true, false);
  // Every down, mid and up block of the tiny UNet is recomputed once in the backward pass.
  EXPECT_GE(checkpoint_recomputation_count() - before_ckpt, 3);
  EXPECT_TRUE(at::allclose(plain.loss, ckpt.loss, 1e-5, 0));  // the same forward values
  EXPECT_TRUE(at::allclose(plain.sample_grad, ckpt.sample_grad, 1e-4, 1e-6));
  EXPECT_TRUE(at::allclose(plain.context_grad, ckpt.context_grad, 1e-4, 1e-6));
  EXPECT_GT(max_abs(plain.context_grad), 0.f);
  int compared = 0;
  for (const auto& [name, g] : plain.params) {
    ASSERT_TRUE(g.defined()) << name;
    ASSERT_TRUE(ckpt.params.at(name).defined()) << name;
    EXPECT_TRUE(at::allclose(g, ckpt.params.at(name), 1e-4, 1e-6)) << name;
    ++compared;
  }
  EXPECT_GT(compared, 100);
}

// The recomputation casts weights to bf16 after the forward's autocast scope has cleared the
// weight cache; were those casts cached, the next forward would read them after the weights
// changed (an optimizer step) instead of casting the new weights.
TEST(GradientCheckpointing, RecomputationLeavesNoStaleCastsInTheAutocastCache) {
  init_torch_runtime();
  auto unet = random_unet(random_unet_config(ModelKind::Depth, false), at::kFloat, 2);
  ASSERT_TRUE(at::autocast::is_autocast_cache_enabled());  // the default, outside the trainer
  unet_grads(unet, true, true);                            // checkpointed bf16 forward + backward
  {
    torch::NoGradGuard no_grad;
    for (auto& p : unet->parameters()) p.mul_(1.5);  // "the optimizer's step"
  }
  unet->eval();
  at::manual_seed(5);
  const auto x = at::randn({1, 5, 16, 16});
  const auto context = at::randn({1, 7, unet->config().cross_attention_dim});
  auto forward = [&] {
    torch::NoGradGuard no_grad;
    AutocastScope autocast(c10::Device(c10::kCPU), at::kBFloat16);
    return unet->forward(x, at::tensor({321}, at::kLong), context).to(at::kFloat);
  };
  const at::Tensor after_backward = forward();
  at::autocast::clear_cache();
  EXPECT_TRUE(at::equal(after_backward, forward()));  // what a cache-free forward computes
}

TEST(GradientCheckpointing, RecomputationRunsUnderTheForwardsAutocast) {
  init_torch_runtime();
  auto unet = random_unet(random_unet_config(ModelKind::Depth, false), at::kFloat, 2);
  const Grads plain32 = unet_grads(unet, false, false);
  const Grads plain16 = unet_grads(unet, false, true);
  const Grads ckpt16 = unet_grads(unet, true, true);
  EXPECT_FALSE(at::equal(plain16.loss, plain32.loss));  // autocast really changed the arithmetic
  // The checkpointed bf16 gradients follow the plain bf16 ones to bf16 precision (autocast
  // caches weight casts only with grad, so the two forwards round differently).
  const float scale = max_abs(plain16.sample_grad);
  const float to_bf16 = max_abs(ckpt16.sample_grad - plain16.sample_grad);
  EXPECT_LT(to_bf16, 5e-2f * test::bf16_error_scale() * scale)
      << "bf16 checkpointed vs plain bf16, relative " << to_bf16 / scale;
  EXPECT_FALSE(autocast_enabled());
}

// The recomputation itself runs in bf16 although the backward pass runs with autocast off:
// the dtype of a matrix product inside the checkpointed piece, forward and recomputation.
TEST(GradientCheckpointing, RecomputationRestoresTheAutocastDtype) {
  init_torch_runtime();
  auto w = at::randn({8, 8}).requires_grad_(true);
  std::vector<at::ScalarType> seen;
  auto fn = [&](const std::vector<at::Tensor>& in) {
    auto y = at::mm(in[0], w);
    seen.push_back(y.scalar_type());
    return std::vector<at::Tensor>{y.to(at::kFloat).sum()};
  };
  auto x = at::randn({4, 8}).requires_grad_(true);
  at::Tensor loss;
  {
    AutocastScope autocast(c10::Device(c10::kCPU), at::kBFloat16);
    loss = checkpointed(fn, {x})[0];
  }
  ASSERT_FALSE(autocast_enabled());
  loss.backward();
  ASSERT_EQ(seen.size(), 2u);  // the forward and the recomputation
  EXPECT_EQ(seen[0], at::kBFloat16);
  EXPECT_EQ(seen[1], at::kBFloat16);  // fp32 here would mean the autocast state was not restored
  EXPECT_TRUE(w.grad().defined());
  EXPECT_FALSE(autocast_enabled());
}

TEST(GradientCheckpointing, CheckpointedFunctionWithoutGradIsPlainCall) {
  auto x = at::randn({3}).requires_grad_(true);
  auto fn = [](const std::vector<at::Tensor>& in) { return std::vector<at::Tensor>{(in[0] * in[0]).sum()}; };
  const auto recomputed_before = checkpoint_recomputation_count();
  const auto y = checkpointed(fn, {x})[0];
  torch::autograd::backward({y});
  EXPECT_EQ(checkpoint_recomputation_count() - recomputed_before, 1);  // the backward recomputed fn
  EXPECT_TRUE(at::allclose(x.grad(), 2 * x.detach()));
  torch::NoGradGuard no_grad;
  const auto before = checkpoint_recomputation_count();
  EXPECT_FALSE(checkpointed(fn, {x})[0].requires_grad());
  EXPECT_EQ(checkpoint_recomputation_count(), before);
}

}  // namespace
}  // namespace texture::diffusion
