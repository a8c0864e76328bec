// CLIPTextModel (transformers 4.36) as a torch::nn::Module whose parameter names are the
// checkpoint's (text_model.embeddings.token_embedding.weight, text_model.encoder.layers.N...),
// so the same module loads a Stable Diffusion text_encoder/ and can be trained (textual
// inversion edits token_embedding). Sizes come from config.json.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <torch/nn/module.h>
#include <torch/nn/modules/container/modulelist.h>
#include <torch/nn/pimpl.h>

#include "nn/diffusion/layers.h"

namespace texture::diffusion {

struct CLIPTextConfig {
  std::int64_t vocab_size = 49408;
  std::int64_t hidden_size = 0;
  std::int64_t intermediate_size = 0;
  std::int64_t num_hidden_layers = 0;
  std::int64_t num_attention_heads = 0;
  std::int64_t max_position_embeddings = 77;
  std::string hidden_act = "quick_gelu";  // gelu (SD2, OpenCLIP) | quick_gelu (SD1, OpenAI)
  double layer_norm_eps = 1e-5;
  std::int64_t eos_token_id = 2;  // transformers' default; 2 selects the legacy pooler rule

  // A transformers config.json (architectures CLIPTextModel or model_type clip_text_model);
  // missing sizes or an unknown activation are an Error naming `path`.
  static CLIPTextConfig from_json(const nlohmann::json& j, const std::string& path);
  nlohmann::json to_json() const;
};

struct CLIPTextOutput {
  torch::Tensor last_hidden_state;           // [B, S, H], final_layer_norm applied
  std::vector<torch::Tensor> hidden_states;  // embeddings + each layer's output (num_layers + 1)
  torch::Tensor pooler_output;               // [B, H]
};

namespace clip_detail {
class EmbeddingImpl;
class EncoderLayerImpl;
}  // namespace clip_detail

class CLIPTextModelImpl : public torch::nn::Module {
 public:
  explicit CLIPTextModelImpl(const CLIPTextConfig& config, LayerAlloc alloc = {});

  // ids [B, S] int64 (S <= max_position_embeddings) -> last_hidden_state [B, S, H]. No
  // attention mask (as SD calls it); the causal mask is always applied.
  torch::Tensor forward(const torch::Tensor& input_ids);
  CLIPTextOutput forward_all(const torch::Tensor& input_ids, bool keep_hidden_states = true);

  const CLIPTextConfig& config() const { return config_; }
  // text_model.embeddings.token_embedding.weight [vocab, H] (textual inversion trains rows of it).
  torch::Tensor& token_embedding();
  // Appends `rows` [n, H] to the token-embedding table (the rows of tokens added to the
  // tokenizer, in id order) and grows config().vocab_size. The parameter stays the same
  // tensor object (its data is replaced), so a module's parameter list still holds it; call
  // before building an optimizer over it.
  void add_token_rows(const torch::Tensor& rows);

 private:
  CLIPTextConfig config_;
  // Registered as text_model.{embeddings.{token,position}_embedding, encoder.layers, final_layer_norm}.
  std::shared_ptr<clip_detail::EmbeddingImpl> token_embedding_, position_embedding_;
  std::vector<std::shared_ptr<clip_detail::EncoderLayerImpl>> layers_;
  LayerNorm final_layer_norm_{nullptr};
};
TORCH_MODULE(CLIPTextModel);

// DIR (config.json + model[.fp16].safetensors) in `dtype` on `device`. A position_ids tensor
// in the file is ignored; any other mismatch is an Error naming the file.
CLIPTextModel load_clip_text(const std::string& dir, c10::ScalarType dtype, const c10::Device& device);

}  // namespace texture::diffusion
