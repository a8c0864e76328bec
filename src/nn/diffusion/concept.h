// A learned concept (METHOD.md s5): the folder `texture learn` writes and `texture paint
// --concept` reads.
//
//   DIR/concept.json                  manifest: format "texture.cpp-concept", version, the
//                                     tokens with their roles, the base depth model, training
//                                     steps, seed, dtype, a loss summary
//   DIR/learned_embeds.safetensors    one F32 tensor [hidden] per token string (the layout of
//                                     diffusers' textual-inversion files)
//   DIR/unet/                         the fine-tuned depth UNet as a diffusers component
//                                     (config.json + diffusion_pytorch_model.safetensors), so
//                                     load_unet reads it like any model's unet/
//   DIR/training/                     the trainer's resume state (nn/training/trainer.h); not
//                                     needed for painting
//
// The UNet is stored in float32 whatever the training dtype: the master weights are float32,
// and the fine-tuning steps (lr 5e-6) are far below float16's resolution of the weights
// (a 1e-4 relative change against fp16's 1e-3), so a half-precision copy would round most
// of the training away and make --resume inexact.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <ATen/Tensor.h>
#include <nlohmann/json.hpp>
#include <torch/nn/module.h>

namespace texture::models {
class ClipTokenizer;
}  // namespace texture::models
namespace texture::diffusion {

class CLIPTextModelImpl;
class UNet2DConditionModelImpl;

inline constexpr const char* kConceptFormat = "texture.cpp-concept";
inline constexpr int kConceptVersion = 1;
inline constexpr const char* kViewTokenPlaceholder = "<D_v>";  // replaced per view in prompts

struct ConceptToken {
  std::string token;      // "<front>", "<S_texture>"
  std::string role;       // "view" | "texture"
  std::string direction;  // view tokens: the direction word (front, left, ...)
  std::string init_word;  // the word(s) whose embedding it started from
};

struct ConceptManifest {
  std::vector<ConceptToken> tokens;
  std::int64_t hidden_size = 0;  // text-encoder width the embeddings belong to
  std::string base_model;        // the depth model trained from (path or repo id)
  // Where base_model resolved to, and its weights' fingerprint (models/model_identity.h):
  // `paint --concept` finds the same model without --depth-model and refuses another one.
  // Empty in concepts learnt before the record existed.
  std::string base_model_folder;
  std::string base_model_weights_hash;
  std::int64_t training_steps = 0;
  std::uint64_t seed = 0;
  std::string dtype = "fp32";            // the training compute dtype (weights are F32)
  nlohmann::json loss = nlohmann::json::object();  // summary: first/last/mean of recent steps

  nlohmann::json to_json() const;
  // Error "PATH: ..." for another format, a newer version, no tokens, a duplicate token, a
  // bad role, or a view token without its direction.
  static ConceptManifest from_json(const nlohmann::json& j, const std::string& path);
  const ConceptToken* view_token(const std::string& direction) const;  // nullptr if none
  const ConceptToken* texture_token() const;                           // nullptr if none
};

struct Concept {
  std::string dir;
  ConceptManifest manifest;
  std::vector<at::Tensor> embeddings;  // float32 [hidden], one per manifest token, same order
  std::string unet_dir() const { return dir + "/unet"; }
};

// Reads and validates DIR: the manifest, every token's embedding (present, 1-D of
// hidden_size, finite) and unet/config.json (a UNet2DConditionModel with 5 input channels:
// the concept is a fine-tuned depth UNet) with a weights file. One-line Errors naming the
// file. The UNet weights themselves are read by load_unet(concept.unet_dir(), ...).
Concept load_concept(const std::string& dir);

// Adds the concept's tokens to `tokenizer` and their rows to `text_encoder` (in order). The
// token ids must continue the encoder's table (tokenizer vocabulary == table rows, as a
// stock SD2 folder has); a hidden-size mismatch or a token the tokenizer already has is an
// Error naming the concept's files.
void apply_concept_tokens(const Concept& learned, models::ClipTokenizer& tokenizer, CLIPTextModelImpl& text_encoder);

// Writes a concept folder: everything goes into DIR.tmp-PID first (`extra`, if given, adds
// more files there, e.g. the trainer state), then replaces DIR, so a reader or a crash never
// sees half a concept. An existing DIR that is not a concept folder (no concept.json) and not
// empty is refused rather than replaced.
void save_concept(const std::string& dir, const ConceptManifest& manifest, const std::vector<at::Tensor>& embeddings,
                  const UNet2DConditionModelImpl& unet,
                  const std::function<void(const std::string& staging_dir)>& extra = {});

// "<front>" for "front".
std::string view_token_for(const std::string& direction);

// A prompt for one view: kViewTokenPlaceholder replaced by the view's token when the prompt
// has it (true returned), else the prompt unchanged (false).
bool substitute_view_token(std::string& prompt, const std::string& view_token);

}  // namespace texture::diffusion
