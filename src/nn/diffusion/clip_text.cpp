#include "nn/diffusion/clip_text.h"

#include <cmath>
#include <limits>

#include <ATen/ATen.h>
#include <torch/nn/modules/container/any.h>

#include "core/error.h"
#include "nn/diffusion/runtime.h"
#include "nn/diffusion/weights.h"
#include "io/safetensors.h"

namespace texture::diffusion {

namespace clip_detail {

class EmbeddingImpl : public torch::nn::Module {
 public:
  EmbeddingImpl(std::int64_t rows, std::int64_t dim, LayerAlloc alloc) {
    weight = register_parameter("weight", at::empty({rows, dim}, at::TensorOptions().dtype(alloc.dtype)));
  }
  torch::Tensor weight;
};

class EncoderLayerImpl : public torch::nn::Module {
 public:
  EncoderLayerImpl(const CLIPTextConfig& c, LayerAlloc alloc) : heads_(c.num_attention_heads) {
    const auto h = c.hidden_size;
    quick_gelu_ = c.hidden_act == "quick_gelu";
    auto self_attn = std::make_shared<torch::nn::Module>();
    q_ = Linear(h, h, true, alloc);
    k_ = Linear(h, h, true, alloc);
    v_ = Linear(h, h, true, alloc);
    out_ = Linear(h, h, true, alloc);
    self_attn->register_module("q_proj", q_.ptr());
    self_attn->register_module("k_proj", k_.ptr());
    self_attn->register_module("v_proj", v_.ptr());
    self_attn->register_module("out_proj", out_.ptr());
    register_module("self_attn", self_attn);
    norm1_ = register_module("layer_norm1", LayerNorm(h, c.layer_norm_eps, alloc));
    auto mlp = std::make_shared<torch::nn::Module>();
    fc1_ = Linear(h, c.intermediate_size, true, alloc);
    fc2_ = Linear(c.intermediate_size, h, true, alloc);
    mlp->register_module("fc1", fc1_.ptr());
    mlp->register_module("fc2", fc2_.ptr());
    register_module("mlp", mlp);
    norm2_ = register_module("layer_norm2", LayerNorm(h, c.layer_norm_eps, alloc));
  }

  // x [B, S, H]; mask [S, S] additive causal mask in x's dtype.
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& mask) {
    const auto b = x.size(0), s = x.size(1), h = x.size(2), d = h / heads_;
    auto y = norm1_->forward(x);
    // transformers scales q by head_dim^-0.5 before the product (not the scores after).
    auto q = (q_->forward(y) * std::pow(static_cast<double>(d), -0.5)).view({b, s, heads_, d}).transpose(1, 2);
    auto k = k_->forward(y).view({b, s, heads_, d}).transpose(1, 2);
    auto v = v_->forward(y).view({b, s, heads_, d}).transpose(1, 2);
    auto scores = at::matmul(q, k.transpose(-1, -2)) + mask;
    auto probs = at::softmax(scores, -1);
    auto attn = at::matmul(probs, v).transpose(1, 2).reshape({b, s, h});
    auto r = x + out_->forward(attn);
    auto m = fc1_->forward(norm2_->forward(r));
    m = quick_gelu_ ? m * at::sigmoid(1.702 * m) : at::gelu(m);
    return r + fc2_->forward(m);
  }

 private:
  std::int64_t heads_;
  bool quick_gelu_ = false;
  Linear q_{nullptr}, k_{nullptr}, v_{nullptr}, out_{nullptr}, fc1_{nullptr}, fc2_{nullptr};
  LayerNorm norm1_{nullptr}, norm2_{nullptr};
};

}  // namespace clip_detail

namespace {

std::int64_t required_int(const nlohmann::json& j, const char* key, const std::string& path) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number_integer() || it->get<std::int64_t>() <= 0)
    fail_file(path, std::string("missing or invalid '") + key + "' (a positive integer)");
  return it->get<std::int64_t>();
}

}  // namespace

CLIPTextConfig CLIPTextConfig::from_json(const nlohmann::json& j, const std::string& path) {
  if (!j.is_object()) fail_file(path, "not a JSON object");
  require_class_name(j, path, "CLIPTextModel");
  CLIPTextConfig c;
  c.vocab_size = required_int(j, "vocab_size", path);
  c.hidden_size = required_int(j, "hidden_size", path);
  c.intermediate_size = required_int(j, "intermediate_size", path);
  c.num_hidden_layers = required_int(j, "num_hidden_layers", path);
  c.num_attention_heads = required_int(j, "num_attention_heads", path);
  c.max_position_embeddings = required_int(j, "max_position_embeddings", path);
  if (c.hidden_size % c.num_attention_heads != 0)
    fail_file(path, "hidden_size " + std::to_string(c.hidden_size) + " is not a multiple of num_attention_heads " +
                        std::to_string(c.num_attention_heads));
  if (j.contains("hidden_act")) {
    if (!j["hidden_act"].is_string()) fail_file(path, "hidden_act is not a string");
    c.hidden_act = j["hidden_act"].get<std::string>();
  }
  if (c.hidden_act != "gelu" && c.hidden_act != "quick_gelu")
    fail_file(path, "hidden_act '" + c.hidden_act + "' is not supported (gelu or quick_gelu)");
  if (j.contains("layer_norm_eps") && j["layer_norm_eps"].is_number()) c.layer_norm_eps = j["layer_norm_eps"].get<double>();
  if (j.contains("eos_token_id") && j["eos_token_id"].is_number_integer())
    c.eos_token_id = j["eos_token_id"].get<std::int64_t>();
  return c;
}

nlohmann::json CLIPTextConfig::to_json() const {
  return {{"architectures", {"CLIPTextModel"}},
          {"model_type", "clip_text_model"},
          {"vocab_size", vocab_size},
          {"hidden_size", hidden_size},
          {"intermediate_size", intermediate_size},
          {"num_hidden_layers", num_hidden_layers},
          {"num_attention_heads", num_attention_heads},
          {"max_position_embeddings", max_position_embeddings},
          {"hidden_act", hidden_act},
          {"layer_norm_eps", layer_norm_eps},
          {"bos_token_id", 49406},
          {"eos_token_id", eos_token_id},
          {"pad_token_id", 1},
          {"attention_dropout", 0.0},
          {"projection_dim", hidden_size}};
}

CLIPTextModelImpl::CLIPTextModelImpl(const CLIPTextConfig& c, LayerAlloc alloc) : config_(c) {
  auto text_model = std::make_shared<torch::nn::Module>();
  auto embeddings = std::make_shared<torch::nn::Module>();
  token_embedding_ = std::make_shared<clip_detail::EmbeddingImpl>(c.vocab_size, c.hidden_size, alloc);
  position_embedding_ = std::make_shared<clip_detail::EmbeddingImpl>(c.max_position_embeddings, c.hidden_size, alloc);
  embeddings->register_module("token_embedding", token_embedding_);
  embeddings->register_module("position_embedding", position_embedding_);
  text_model->register_module("embeddings", embeddings);
  auto encoder = std::make_shared<torch::nn::Module>();
  auto layers = std::make_shared<torch::nn::Module>();
  for (std::int64_t i = 0; i < c.num_hidden_layers; ++i) {
    layers_.push_back(std::make_shared<clip_detail::EncoderLayerImpl>(c, alloc));
    layers->register_module(std::to_string(i), layers_.back());
  }
  encoder->register_module("layers", layers);
  text_model->register_module("encoder", encoder);
  final_layer_norm_ = LayerNorm(c.hidden_size, c.layer_norm_eps, alloc);
  text_model->register_module("final_layer_norm", final_layer_norm_.ptr());
  register_module("text_model", text_model);
}

torch::Tensor& CLIPTextModelImpl::token_embedding() { return token_embedding_->weight; }

void CLIPTextModelImpl::add_token_rows(const torch::Tensor& rows) {
  auto& w = token_embedding_->weight;
  if (rows.dim() != 2 || rows.size(1) != w.size(1))
    fail("CLIP text encoder: new token rows must be [n, " + std::to_string(w.size(1)) + "], got " +
         std::to_string(rows.dim()) + "-D" + (rows.dim() == 2 ? " with " + std::to_string(rows.size(1)) + " columns" : ""));
  if (!at::isfinite(rows).all().item<bool>()) fail("CLIP text encoder: new token rows are not finite");
  torch::NoGradGuard no_grad;
  // set_data keeps the registered parameter object (and any requires_grad flag) while the
  // table grows; the rows are converted to the table's dtype and device.
  w.set_data(at::cat({w.detach(), rows.detach().to(w.options())}, 0));
  config_.vocab_size = w.size(0);
}

torch::Tensor CLIPTextModelImpl::forward(const torch::Tensor& input_ids) {
  return forward_all(input_ids, false).last_hidden_state;
}

CLIPTextOutput CLIPTextModelImpl::forward_all(const torch::Tensor& input_ids, bool keep_hidden_states) {
  if (input_ids.dim() != 2) fail("CLIP text encoder: input_ids must be [batch, seq]");
  const auto seq = input_ids.size(1);
  if (seq > config_.max_position_embeddings || seq == 0)
    fail("CLIP text encoder: sequence length " + std::to_string(seq) + " outside 1.." +
         std::to_string(config_.max_position_embeddings));
  const auto ids = input_ids.to(token_embedding_->weight.device(), at::kLong);
  const auto min_id = ids.min().item<std::int64_t>(), max_id = ids.max().item<std::int64_t>();
  if (min_id < 0 || max_id >= config_.vocab_size)
    fail("CLIP text encoder: token id " + std::to_string(min_id < 0 ? min_id : max_id) + " outside the vocabulary of " +
         std::to_string(config_.vocab_size));
  // position_ids are always arange(seq): a checkpoint's stored position_ids buffer is ignored.
  auto x = at::embedding(token_embedding_->weight, ids) +
           position_embedding_->weight.slice(0, 0, seq).unsqueeze(0);
  const auto opts = x.options();
  // transformers' causal mask: finfo(dtype).min above the diagonal, 0 elsewhere.
  const double lowest = x.scalar_type() == at::kDouble ? std::numeric_limits<double>::lowest()
                        : x.scalar_type() == at::kBFloat16 ? -3.3895313892515355e38
                                                           : static_cast<double>(std::numeric_limits<float>::lowest());
  const auto mask = at::full({seq, seq}, lowest, opts).triu(1);
  CLIPTextOutput out;
  if (keep_hidden_states) out.hidden_states.push_back(x);
  for (auto& layer : layers_) {
    x = layer->forward(x, mask);
    if (keep_hidden_states) out.hidden_states.push_back(x);
  }
  out.last_hidden_state = final_layer_norm_->forward(x);
  // transformers 4.36: eos_token_id == 2 (old configs) pools at argmax(ids), otherwise at the
  // first eos token (row 0 when a row has none).
  const auto rows = at::arange(ids.size(0), ids.options());
  const auto pos = config_.eos_token_id == 2 ? ids.argmax(-1) : (ids == config_.eos_token_id).to(at::kInt).argmax(-1);
  out.pooler_output = out.last_hidden_state.index({rows, pos});
  return out;
}

CLIPTextModel load_clip_text(const std::string& dir, c10::ScalarType dtype, const c10::Device& device) {
  init_torch_runtime();
  const auto config = CLIPTextConfig::from_json(read_component_config(dir), dir + "/config.json");
  CLIPTextModel model(config, LayerAlloc{dtype});
  const auto file = SafetensorsFile::open(find_weights_file(dir, "model"));
  load_weights(*model, *file, dtype);
  model->to(device);
  model->eval();
  return model;
}

}  // namespace texture::diffusion
