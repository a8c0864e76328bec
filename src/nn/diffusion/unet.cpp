#include "nn/diffusion/unet.h"

#include <cmath>

#include <ATen/ATen.h>
#include <torch/nn/modules/container/modulelist.h>
#include <torch/nn/modules/dropout.h>
#include <torch/utils.h>

#include "core/error.h"
#include "nn/diffusion/attention.h"
#include "nn/diffusion/blocks.h"
#include "nn/diffusion/checkpointing.h"
#include "nn/diffusion/deep_cache.h"
#include "nn/diffusion/weights.h"

namespace texture::diffusion {
namespace {

using json = nlohmann::json;

// ---- config.json reading -------------------------------------------------------------------

struct ConfigReader {
  const json& j;
  const std::string& path;

  bool has(const char* key) const { return j.contains(key) && !j[key].is_null(); }
  [[noreturn]] void bad(const char* key, const std::string& what) const {
    fail_file(path, std::string(key) + " " + what);
  }
  std::int64_t integer(const char* key, std::int64_t def) const {
    if (!has(key)) return def;
    if (!j[key].is_number_integer()) bad(key, "must be an integer");
    return j[key].get<std::int64_t>();
  }
  double number(const char* key, double def) const {
    if (!has(key)) return def;
    if (!j[key].is_number()) bad(key, "must be a number");
    return j[key].get<double>();
  }
  bool boolean(const char* key, bool def) const {
    if (!has(key)) return def;
    if (!j[key].is_boolean()) bad(key, "must be true or false");
    return j[key].get<bool>();
  }
  std::string string(const char* key, const std::string& def) const {
    if (!has(key)) return def;
    if (!j[key].is_string()) bad(key, "must be a string");
    return j[key].get<std::string>();
  }
  std::vector<std::string> strings(const char* key) const {
    if (!has(key) || !j[key].is_array()) bad(key, "must be a list of strings");
    std::vector<std::string> r;
    for (const auto& v : j[key]) {
      if (!v.is_string()) bad(key, "must be a list of strings");
      r.push_back(v.get<std::string>());
    }
    return r;
  }
  // An integer or a list of integers, broadcast to `n` entries.
  std::vector<std::int64_t> per_block(const char* key, std::size_t n, std::int64_t def) const {
    if (!has(key)) return std::vector<std::int64_t>(n, def);
    const auto& v = j[key];
    if (v.is_number_integer()) return std::vector<std::int64_t>(n, v.get<std::int64_t>());
    if (!v.is_array() || v.size() != n) bad(key, "must be an integer or a list of " + std::to_string(n) + " integers");
    std::vector<std::int64_t> r;
    for (const auto& e : v) {
      if (!e.is_number_integer() || e.get<std::int64_t>() <= 0) bad(key, "must hold positive integers");
      r.push_back(e.get<std::int64_t>());
    }
    return r;
  }
  // Keys of UNet variants this implementation does not have must be absent / null / the default.
  void require_null(const char* key) const {
    if (has(key)) bad(key, "is not supported (only the SD 1.x / 2.x UNet family is)");
  }
  void require_value(const char* key, const json& expected) const {
    if (has(key) && j[key] != expected) bad(key, "= " + j[key].dump() + " is not supported (expected " + expected.dump() + ")");
  }
};

}  // namespace

UNetConfig UNetConfig::from_json(const json& j, const std::string& path) {
  ConfigReader r{j, path};
  UNetConfig c;
  c.in_channels = r.integer("in_channels", 4);
  c.out_channels = r.integer("out_channels", 4);
  if (!r.has("block_out_channels")) r.bad("block_out_channels", "is missing");
  const auto& boc = j["block_out_channels"];
  if (!boc.is_array() || boc.empty()) r.bad("block_out_channels", "must be a non-empty list");
  for (const auto& v : boc) {
    if (!v.is_number_integer() || v.get<std::int64_t>() <= 0) r.bad("block_out_channels", "must hold positive integers");
    c.block_out_channels.push_back(v.get<std::int64_t>());
  }
  const std::size_t n = c.block_out_channels.size();
  c.down_block_types = r.has("down_block_types") ? r.strings("down_block_types") : std::vector<std::string>{};
  c.up_block_types = r.has("up_block_types") ? r.strings("up_block_types") : std::vector<std::string>{};
  if (c.down_block_types.size() != n || c.up_block_types.size() != n)
    fail_file(path, "down_block_types and up_block_types must each have one entry per block_out_channels entry");
  for (const auto& t : c.down_block_types)
    if (t != "CrossAttnDownBlock2D" && t != "DownBlock2D") r.bad("down_block_types", "entry " + t + " is not supported");
  for (const auto& t : c.up_block_types)
    if (t != "CrossAttnUpBlock2D" && t != "UpBlock2D") r.bad("up_block_types", "entry " + t + " is not supported");
  c.mid_block_type = r.string("mid_block_type", "UNetMidBlock2DCrossAttn");
  if (c.mid_block_type != "UNetMidBlock2DCrossAttn") r.bad("mid_block_type", "= " + c.mid_block_type + " is not supported");
  c.layers_per_block = r.integer("layers_per_block", 2);
  // diffusers 0.25: num_attention_heads = num_attention_heads or attention_head_dim; the
  // latter is, despite its name, the head count in these configs (README "quirks").
  c.attention_heads = r.has("num_attention_heads") ? r.per_block("num_attention_heads", n, 8)
                                                   : r.per_block("attention_head_dim", n, 8);
  c.transformer_layers_per_block = r.per_block("transformer_layers_per_block", n, 1);
  c.cross_attention_dim = r.integer("cross_attention_dim", 1280);
  if (r.has("cross_attention_dim") && !j["cross_attention_dim"].is_number_integer())
    r.bad("cross_attention_dim", "must be one integer");
  c.norm_num_groups = r.integer("norm_num_groups", 32);
  c.norm_eps = r.number("norm_eps", 1e-5);
  c.use_linear_projection = r.boolean("use_linear_projection", false);
  c.flip_sin_to_cos = r.boolean("flip_sin_to_cos", true);
  c.freq_shift = r.number("freq_shift", 0);
  c.downsample_padding = r.integer("downsample_padding", 1);
  c.mid_block_scale_factor = r.number("mid_block_scale_factor", 1);
  c.upcast_attention = r.boolean("upcast_attention", false);
  c.sample_size = r.integer("sample_size", 64);

  r.require_value("act_fn", "silu");
  r.require_value("resnet_time_scale_shift", "default");
  r.require_value("time_embedding_type", "positional");
  r.require_value("conv_in_kernel", 3);
  r.require_value("conv_out_kernel", 3);
  r.require_value("dual_cross_attention", false);
  r.require_value("only_cross_attention", false);
  r.require_value("resnet_skip_time_act", false);
  r.require_value("resnet_out_scale_factor", 1.0);
  r.require_value("attention_type", "default");
  r.require_value("class_embeddings_concat", false);
  for (const char* key : {"class_embed_type", "addition_embed_type", "num_class_embeds", "encoder_hid_dim",
                          "encoder_hid_dim_type", "time_cond_proj_dim", "time_embedding_dim", "time_embedding_act_fn",
                          "timestep_post_act", "cross_attention_norm", "projection_class_embeddings_input_dim",
                          "reverse_transformer_layers_per_block", "addition_time_embed_dim"})
    r.require_null(key);
  if (r.has("mid_block_only_cross_attention") && j["mid_block_only_cross_attention"] != false)
    r.bad("mid_block_only_cross_attention", "is not supported");

  for (auto ch : c.block_out_channels)
    if (ch % c.norm_num_groups != 0)
      fail_file(path, "block_out_channels " + std::to_string(ch) + " is not a multiple of norm_num_groups " +
                          std::to_string(c.norm_num_groups));
  for (std::size_t i = 0; i < n; ++i)
    if (c.block_out_channels[i] % c.attention_heads[i] != 0)
      fail_file(path, "block " + std::to_string(i) + ": " + std::to_string(c.block_out_channels[i]) +
                          " channels do not split into " + std::to_string(c.attention_heads[i]) + " heads");
  if (c.in_channels <= 0 || c.out_channels <= 0 || c.layers_per_block <= 0 || c.cross_attention_dim <= 0 ||
      c.block_out_channels[0] % 2 != 0)
    fail_file(path, "in_channels, out_channels, layers_per_block, cross_attention_dim must be positive and "
                    "block_out_channels[0] even");
  return c;
}

json UNetConfig::to_json() const {
  json j;
  j["_class_name"] = "UNet2DConditionModel";
  j["_diffusers_version"] = "0.25.0";
  j["act_fn"] = "silu";
  j["addition_embed_type"] = nullptr;
  j["addition_embed_type_num_heads"] = 64;
  j["addition_time_embed_dim"] = nullptr;
  j["attention_head_dim"] = attention_heads;  // the head count, as diffusers configs spell it
  j["attention_type"] = "default";
  j["block_out_channels"] = block_out_channels;
  j["center_input_sample"] = false;
  j["class_embed_type"] = nullptr;
  j["class_embeddings_concat"] = false;
  j["conv_in_kernel"] = 3;
  j["conv_out_kernel"] = 3;
  j["cross_attention_dim"] = cross_attention_dim;
  j["cross_attention_norm"] = nullptr;
  j["down_block_types"] = down_block_types;
  j["downsample_padding"] = downsample_padding;
  j["dropout"] = 0.0;
  j["dual_cross_attention"] = false;
  j["encoder_hid_dim"] = nullptr;
  j["encoder_hid_dim_type"] = nullptr;
  j["flip_sin_to_cos"] = flip_sin_to_cos;
  j["freq_shift"] = freq_shift;
  j["in_channels"] = in_channels;
  j["layers_per_block"] = layers_per_block;
  j["mid_block_only_cross_attention"] = nullptr;
  j["mid_block_scale_factor"] = mid_block_scale_factor;
  j["mid_block_type"] = mid_block_type;
  j["norm_eps"] = norm_eps;
  j["norm_num_groups"] = norm_num_groups;
  j["num_attention_heads"] = nullptr;
  j["num_class_embeds"] = nullptr;
  j["only_cross_attention"] = false;
  j["out_channels"] = out_channels;
  j["projection_class_embeddings_input_dim"] = nullptr;
  j["resnet_out_scale_factor"] = 1.0;
  j["resnet_skip_time_act"] = false;
  j["resnet_time_scale_shift"] = "default";
  j["reverse_transformer_layers_per_block"] = nullptr;
  j["sample_size"] = sample_size;
  j["time_cond_proj_dim"] = nullptr;
  j["time_embedding_act_fn"] = nullptr;
  j["time_embedding_dim"] = nullptr;
  j["time_embedding_type"] = "positional";
  j["timestep_post_act"] = nullptr;
  j["transformer_layers_per_block"] = transformer_layers_per_block;
  j["up_block_types"] = up_block_types;
  j["upcast_attention"] = upcast_attention;
  j["use_linear_projection"] = use_linear_projection;
  return j;
}

namespace unet_detail {

// ---- blocks ----------------------------------------------------------------------------------

class TimestepEmbeddingImpl : public torch::nn::Module {
 public:
  TimestepEmbeddingImpl(std::int64_t in, std::int64_t dim, LayerAlloc a) {
    linear_1 = register_module("linear_1", Linear(in, dim, true, a));
    linear_2 = register_module("linear_2", Linear(dim, dim, true, a));
  }
  torch::Tensor forward(const torch::Tensor& x) { return linear_2->forward(at::silu(linear_1->forward(x))); }
  Linear linear_1{nullptr}, linear_2{nullptr};
};

// diffusers' GEGLU: proj to 2x inner, value * gelu(gate) (value first, exact erf GELU).
class GEGLUImpl : public torch::nn::Module {
 public:
  GEGLUImpl(std::int64_t in, std::int64_t out, LayerAlloc a) { proj = register_module("proj", Linear(in, out * 2, true, a)); }
  torch::Tensor forward(const torch::Tensor& x) {
    auto hg = proj->forward(x).chunk(2, -1);
    if (!plain_inference_mode()) return hg[0] * at::gelu(hg[1]);
    // Inference: the gate half is a strided view, on which libtorch's bf16 gelu and mul take
    // slow non-vectorised loops; one contiguous copy, then gelu_ and mul_ in place: 66 -> 6 ms
    // for [2, 4096, 2560] bf16 on 2 threads (docs/PERFORMANCE.md). Autograd needs gelu's input,
    // hence only without it.
    at::Tensor gate = hg[1].contiguous();
    at::gelu_(gate);
    return gate.mul_(hg[0]);
  }
  Linear proj{nullptr};
};
TORCH_MODULE(GEGLU);

// FeedForward: net = [GEGLU, Dropout, Linear] so that the keys are ff.net.0.proj / ff.net.2.
class FeedForwardImpl : public torch::nn::Module {
 public:
  FeedForwardImpl(std::int64_t dim, LayerAlloc a) {
    const std::int64_t inner = dim * 4;
    geglu = GEGLU(dim, inner, a);
    out = Linear(inner, dim, true, a);
    net = register_module("net", torch::nn::ModuleList());
    net->push_back(geglu);
    net->push_back(torch::nn::Dropout(0.0));
    net->push_back(out);
  }
  torch::Tensor forward(const torch::Tensor& x) { return out->forward(geglu->forward(x)); }
  torch::nn::ModuleList net{nullptr};
  GEGLU geglu{nullptr};
  Linear out{nullptr};
};
TORCH_MODULE(FeedForward);

class BasicTransformerBlockImpl : public torch::nn::Module {
 public:
  BasicTransformerBlockImpl(std::int64_t dim, std::int64_t heads, std::int64_t cross_dim, bool upcast, LayerAlloc a) {
    norm1 = register_module("norm1", LayerNorm(dim, 1e-5, a));
    AttentionOptions o;
    o.query_dim = dim;
    o.heads = heads;
    o.dim_head = dim / heads;
    o.upcast_softmax = upcast;
    o.alloc = a;
    attn1 = register_module("attn1", Attention(o));
    norm2 = register_module("norm2", LayerNorm(dim, 1e-5, a));
    o.cross_attention_dim = cross_dim;
    attn2 = register_module("attn2", Attention(o));
    norm3 = register_module("norm3", LayerNorm(dim, 1e-5, a));
    ff = register_module("ff", FeedForward(dim, a));
  }
  torch::Tensor forward(torch::Tensor x, const torch::Tensor& context) {
    if (!plain_inference_mode()) {
      x = attn1->forward(norm1->forward(x)) + x;
      x = attn2->forward(norm2->forward(x), context) + x;
      return ff->forward(norm3->forward(x)) + x;
    }
    // Inference: each branch returns a fresh tensor, so the residuals are added into it.
    x = attn1->forward(norm1->forward(x)).add_(x);
    x = attn2->forward(norm2->forward(x), context).add_(x);
    return ff->forward(norm3->forward(x)).add_(x);
  }
  LayerNorm norm1{nullptr}, norm2{nullptr}, norm3{nullptr};
  Attention attn1{nullptr}, attn2{nullptr};
  FeedForward ff{nullptr};
};
TORCH_MODULE(BasicTransformerBlock);

// Transformer2DModel (continuous input). Its GroupNorm eps is hard-coded 1e-6 in diffusers.
class Transformer2DImpl : public torch::nn::Module {
 public:
  Transformer2DImpl(const UNetConfig& c, std::int64_t channels, std::int64_t heads, std::int64_t layers, LayerAlloc a)
      : linear_(c.use_linear_projection) {
    norm = register_module("norm", GroupNorm(c.norm_num_groups, channels, 1e-6, a));
    if (linear_)
      proj_in_linear = register_module("proj_in", Linear(channels, channels, true, a));
    else
      proj_in_conv = register_module("proj_in", Conv2d(channels, channels, 1, 1, 0, true, a));
    blocks = register_module("transformer_blocks", torch::nn::ModuleList());
    for (std::int64_t i = 0; i < layers; ++i) {
      auto b = BasicTransformerBlock(channels, heads, c.cross_attention_dim, c.upcast_attention, a);
      blocks->push_back(b);
      block_list.push_back(b);
    }
    if (linear_)
      proj_out_linear = register_module("proj_out", Linear(channels, channels, true, a));
    else
      proj_out_conv = register_module("proj_out", Conv2d(channels, channels, 1, 1, 0, true, a));
  }
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& context) {
    const auto B = x.size(0), C = x.size(1), H = x.size(2), W = x.size(3);
    auto h = norm->forward(x);
    if (!linear_) h = proj_in_conv->forward(h);
    h = h.permute({0, 2, 3, 1}).reshape({B, H * W, C});
    if (linear_) h = proj_in_linear->forward(h);
    for (auto& b : block_list) h = b->forward(h, context);
    if (linear_) h = proj_out_linear->forward(h);
    h = h.reshape({B, H, W, C}).permute({0, 3, 1, 2}).contiguous();
    if (!linear_) h = proj_out_conv->forward(h);
    return plain_inference_mode() ? h.add_(x) : h + x;
  }

 private:
  bool linear_;
  GroupNorm norm{nullptr};
  Linear proj_in_linear{nullptr}, proj_out_linear{nullptr};
  Conv2d proj_in_conv{nullptr}, proj_out_conv{nullptr};
  torch::nn::ModuleList blocks{nullptr};
  std::vector<BasicTransformerBlock> block_list;
};
TORCH_MODULE(Transformer2D);

ResnetOptions resnet_options(const UNetConfig& c, std::int64_t in, std::int64_t out, LayerAlloc a) {
  ResnetOptions o;
  o.in_channels = in;
  o.out_channels = out;
  o.temb_channels = c.block_out_channels[0] * 4;
  o.groups = c.norm_num_groups;
  o.eps = c.norm_eps;
  o.alloc = a;
  return o;
}

// CrossAttnDownBlock2D / DownBlock2D.
class DownBlockImpl : public torch::nn::Module {
 public:
  DownBlockImpl(const UNetConfig& c, std::size_t i, std::int64_t in, std::int64_t out, bool cross, bool downsample,
                LayerAlloc a) {
    resnets = register_module("resnets", torch::nn::ModuleList());
    if (cross) attentions = register_module("attentions", torch::nn::ModuleList());
    for (std::int64_t l = 0; l < c.layers_per_block; ++l) {
      auto r = ResnetBlock2D(resnet_options(c, l == 0 ? in : out, out, a));
      resnets->push_back(r);
      resnet_list.push_back(r);
      if (cross) {
        auto t = Transformer2D(c, out, c.attention_heads[i], c.transformer_layers_per_block[i], a);
        attentions->push_back(t);
        attention_list.push_back(t);
      }
    }
    if (downsample) {
      downsamplers = register_module("downsamplers", torch::nn::ModuleList());
      downsampler = Downsample2D(out, c.downsample_padding, a);
      downsamplers->push_back(downsampler);
    }
  }
  // Appends every output to `skips` (the res_samples of diffusers). DeepCache's cached steps
  // pass `layers`: then only the first `layers` layers run, never the downsampler.
  torch::Tensor forward(torch::Tensor h, const torch::Tensor& temb, const torch::Tensor& context,
                        std::vector<torch::Tensor>& skips, std::size_t layers = SIZE_MAX) {
    for (std::size_t l = 0; l < resnet_list.size() && l < layers; ++l) {
      h = resnet_list[l]->forward(h, temb);
      if (!attention_list.empty()) h = attention_list[l]->forward(h, context);
      skips.push_back(h);
    }
    if (layers != SIZE_MAX) return h;  // the downsampler is deep for every branch at this level
    if (downsampler) {
      h = downsampler->forward(h);
      skips.push_back(h);
    }
    return h;
  }
  torch::nn::ModuleList resnets{nullptr}, attentions{nullptr}, downsamplers{nullptr};
  std::vector<ResnetBlock2D> resnet_list;
  std::vector<Transformer2D> attention_list;
  Downsample2D downsampler{nullptr};
};

class MidBlockImpl : public torch::nn::Module {
 public:
  MidBlockImpl(const UNetConfig& c, LayerAlloc a) {
    const auto ch = c.block_out_channels.back();
    auto o = resnet_options(c, ch, ch, a);
    o.output_scale_factor = c.mid_block_scale_factor;
    resnets = register_module("resnets", torch::nn::ModuleList());
    attentions = register_module("attentions", torch::nn::ModuleList());
    r0 = ResnetBlock2D(o);
    r1 = ResnetBlock2D(o);
    attn = Transformer2D(c, ch, c.attention_heads.back(), c.transformer_layers_per_block.back(), a);
    resnets->push_back(r0);
    resnets->push_back(r1);
    attentions->push_back(attn);
  }
  torch::Tensor forward(torch::Tensor h, const torch::Tensor& temb, const torch::Tensor& context) {
    h = r0->forward(h, temb);
    h = attn->forward(h, context);
    return r1->forward(h, temb);
  }
  torch::nn::ModuleList resnets{nullptr}, attentions{nullptr};
  ResnetBlock2D r0{nullptr}, r1{nullptr};
  Transformer2D attn{nullptr};
};

// CrossAttnUpBlock2D / UpBlock2D: layers_per_block + 1 resnets, each fed cat([h, skip]).
class UpBlockImpl : public torch::nn::Module {
 public:
  UpBlockImpl(const UNetConfig& c, std::size_t i, std::int64_t in, std::int64_t out, std::int64_t prev_out, bool cross,
              bool upsample, std::int64_t heads, std::int64_t layers, LayerAlloc a) {
    resnets = register_module("resnets", torch::nn::ModuleList());
    if (cross) attentions = register_module("attentions", torch::nn::ModuleList());
    const std::int64_t n = c.layers_per_block + 1;
    for (std::int64_t l = 0; l < n; ++l) {
      const std::int64_t skip_ch = l == n - 1 ? in : out;
      const std::int64_t res_in = l == 0 ? prev_out : out;
      auto r = ResnetBlock2D(resnet_options(c, res_in + skip_ch, out, a));
      resnets->push_back(r);
      resnet_list.push_back(r);
      if (cross) {
        auto t = Transformer2D(c, out, heads, layers, a);
        attentions->push_back(t);
        attention_list.push_back(t);
      }
    }
    if (upsample) {
      upsamplers = register_module("upsamplers", torch::nn::ModuleList());
      upsampler = Upsample2D(out, a);
      upsamplers->push_back(upsampler);
    }
    (void)i;
  }
  std::size_t num_resnets() const { return resnet_list.size(); }
  // `skips` holds the skips of the layers run, the last one used first. DeepCache: the layers
  // before `first_layer` are not run (h is then what enters that layer), and *entering, when
  // set, receives what enters layer `record_layer`.
  torch::Tensor forward(torch::Tensor h, const torch::Tensor& temb, const torch::Tensor& context,
                        std::vector<torch::Tensor> skips, const std::vector<std::int64_t>& upsample_size,
                        std::size_t first_layer = 0, std::size_t record_layer = 0, torch::Tensor* entering = nullptr) {
    for (std::size_t l = first_layer; l < resnet_list.size(); ++l) {
      if (l == record_layer && entering) *entering = h;
      h = at::cat({h, skips.back()}, 1);  // current hidden first, skip second
      skips.pop_back();
      h = resnet_list[l]->forward(h, temb);
      if (!attention_list.empty()) h = attention_list[l]->forward(h, context);
    }
    if (upsampler) h = upsampler->forward(h, upsample_size);
    return h;
  }
  torch::nn::ModuleList resnets{nullptr}, attentions{nullptr}, upsamplers{nullptr};
  std::vector<ResnetBlock2D> resnet_list;
  std::vector<Transformer2D> attention_list;
  Upsample2D upsampler{nullptr};
};

}  // namespace unet_detail

// ---- the model -------------------------------------------------------------------------------

using namespace unet_detail;

UNet2DConditionModelImpl::UNet2DConditionModelImpl(const UNetConfig& config, LayerAlloc a) : config_(config) {
  const auto& c = config_;
  const auto& boc = c.block_out_channels;
  const std::size_t n = boc.size();
  const std::int64_t temb_dim = boc[0] * 4;
  conv_in_ = register_module("conv_in", Conv2d(c.in_channels, boc[0], 3, 1, 1, true, a));
  time_embedding_ = register_module("time_embedding", std::make_shared<TimestepEmbeddingImpl>(boc[0], temb_dim, a));

  auto down = register_module("down_blocks", torch::nn::ModuleList());
  std::int64_t out = boc[0];
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t in = out;
    out = boc[i];
    auto b = std::make_shared<DownBlockImpl>(c, i, in, out, c.down_block_types[i] == "CrossAttnDownBlock2D", i + 1 < n, a);
    down->push_back(b);
    down_blocks_.push_back(b);
  }
  mid_block_ = register_module("mid_block", std::make_shared<MidBlockImpl>(c, a));

  auto up = register_module("up_blocks", torch::nn::ModuleList());
  std::vector<std::int64_t> rboc(boc.rbegin(), boc.rend());
  std::vector<std::int64_t> rheads(c.attention_heads.rbegin(), c.attention_heads.rend());
  std::vector<std::int64_t> rlayers(c.transformer_layers_per_block.rbegin(), c.transformer_layers_per_block.rend());
  out = rboc[0];
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t prev = out;
    out = rboc[i];
    const std::int64_t in = rboc[std::min(i + 1, n - 1)];
    auto b = std::make_shared<UpBlockImpl>(c, i, in, out, prev, c.up_block_types[i] == "CrossAttnUpBlock2D", i + 1 < n,
                                           rheads[i], rlayers[i], a);
    up->push_back(b);
    up_blocks_.push_back(b);
  }
  conv_norm_out_ = register_module("conv_norm_out", GroupNorm(c.norm_num_groups, boc[0], c.norm_eps, a));
  conv_out_ = register_module("conv_out", Conv2d(boc[0], c.out_channels, 3, 1, 1, true, a));
}

std::int64_t UNet2DConditionModelImpl::spatial_multiple() const {
  return std::int64_t(1) << (config_.block_out_channels.size() - 1);
}

void UNet2DConditionModelImpl::capture(const char* name, const torch::Tensor& t) {
  if (capture_) (*capture_)[name] = t.detach().clone();
}

std::pair<torch::Tensor, torch::Tensor> UNet2DConditionModelImpl::embed(const torch::Tensor& sample,
                                                                        const torch::Tensor& timesteps,
                                                                        const torch::Tensor& encoder_hidden_states) {
  const auto& c = config_;
  if (sample.dim() != 4 || sample.size(1) != c.in_channels)
    fail("unet: sample must be [B, " + std::to_string(c.in_channels) + ", h, w], got " + std::to_string(sample.dim()) +
         "-D with " + (sample.dim() > 1 ? std::to_string(sample.size(1)) : std::string("?")) + " channels");
  const auto B = sample.size(0);
  if (encoder_hidden_states.dim() != 3 || encoder_hidden_states.size(0) != B ||
      encoder_hidden_states.size(2) != c.cross_attention_dim)
    fail("unet: encoder_hidden_states must be [" + std::to_string(B) + ", seq, " + std::to_string(c.cross_attention_dim) +
         "]");
  torch::Tensor t = timesteps.reshape({-1}).to(sample.device());
  if (t.numel() == 1)
    t = t.expand({B});
  else if (t.numel() != B)
    fail("unet: " + std::to_string(t.numel()) + " timesteps for a batch of " + std::to_string(B));
  const auto dtype = sample.scalar_type();

  // Sinusoidal embedding in float32 (diffusers get_timestep_embedding), [sin, cos] -> [cos, sin].
  const std::int64_t half = c.block_out_channels[0] / 2;
  auto exponent = at::arange(half, sample.options().dtype(at::kFloat)) * float(-std::log(10000.0));
  exponent = exponent / float(double(half) - c.freq_shift);
  auto args = t.to(at::kFloat).unsqueeze(1) * at::exp(exponent).unsqueeze(0);
  auto emb = at::cat({at::sin(args), at::cos(args)}, -1);
  if (c.flip_sin_to_cos) emb = at::cat({emb.narrow(1, half, half), emb.narrow(1, 0, half)}, -1);
  capture("time_proj", emb);
  auto temb = time_embedding_->forward(emb.to(dtype));
  capture("time_embedding", temb);

  return {temb, encoder_hidden_states.to(dtype)};
}

torch::Tensor UNet2DConditionModelImpl::forward(const torch::Tensor& sample, const torch::Tensor& timesteps,
                                                const torch::Tensor& encoder_hidden_states) {
  const auto [temb, context] = embed(sample, timesteps, encoder_hidden_states);
  auto h = conv_in_->forward(sample);
  capture("conv_in", h);
  std::vector<torch::Tensor> skips{h};
  const bool checkpoint = checkpointing_ && is_training() && at::GradMode::is_enabled();
  for (std::size_t i = 0; i < down_blocks_.size(); ++i) {
    if (checkpoint) {
      auto* block = down_blocks_[i].get();
      const auto outs = checkpointed(
          [block](const std::vector<torch::Tensor>& in) {
            std::vector<torch::Tensor> block_skips;
            block->forward(in[0], in[1], in[2], block_skips);
            return block_skips;  // the block's output is its last skip
          },
          {h, temb, context});
      skips.insert(skips.end(), outs.begin(), outs.end());
      h = outs.back();
    } else {
      h = down_blocks_[i]->forward(h, temb, context, skips);
    }
    if (capture_) capture(("down_blocks." + std::to_string(i)).c_str(), h);
  }
  if (checkpoint) {
    auto* block = mid_block_.get();
    h = checkpointed([block](const std::vector<torch::Tensor>& in) { return std::vector<torch::Tensor>{block->forward(in[0], in[1], in[2])}; },
                     {h, temb, context})[0];
  } else {
    h = mid_block_->forward(h, temb, context);
  }
  capture("mid_block", h);

  // Latents that are not a multiple of the overall up factor get explicit upsample sizes.
  const std::int64_t factor = std::int64_t(1) << (up_blocks_.size() - 1);
  const bool explicit_sizes = sample.size(2) % factor != 0 || sample.size(3) % factor != 0;
  for (std::size_t i = 0; i < up_blocks_.size(); ++i) {
    const std::size_t k = up_blocks_[i]->num_resnets();
    if (skips.size() < k) fail("unet: internal skip bookkeeping mismatch");
    std::vector<torch::Tensor> mine(skips.end() - static_cast<std::ptrdiff_t>(k), skips.end());
    skips.resize(skips.size() - k);
    std::vector<std::int64_t> size;
    if (i + 1 < up_blocks_.size() && explicit_sizes && !skips.empty())
      size = {skips.back().size(2), skips.back().size(3)};
    if (checkpoint) {
      auto* block = up_blocks_[i].get();
      std::vector<torch::Tensor> in{h, temb, context};
      in.insert(in.end(), mine.begin(), mine.end());
      h = checkpointed(
          [block, size](const std::vector<torch::Tensor>& v) {
            return std::vector<torch::Tensor>{
                block->forward(v[0], v[1], v[2], std::vector<torch::Tensor>(v.begin() + 3, v.end()), size)};
          },
          in)[0];
    } else {
      h = up_blocks_[i]->forward(h, temb, context, std::move(mine), size);
    }
    if (capture_) capture(("up_blocks." + std::to_string(i)).c_str(), h);
  }
  h = conv_norm_out_->forward(h);
  capture("conv_norm_out", h);
  h = conv_out_->forward(at::silu(h));
  capture("conv_out", h);
  return h;
}

torch::Tensor UNet2DConditionModelImpl::forward_deep_cache(const torch::Tensor& sample, const torch::Tensor& timesteps,
                                                           const torch::Tensor& encoder_hidden_states,
                                                           const CacheBranch& branch, DeepCacheFeatures& features,
                                                           bool full) {
  branch.check(config_);
  if (!full && !features.hidden.defined()) fail("unet: a cached DeepCache step needs a full pass first");
  const auto [temb, context] = embed(sample, timesteps, encoder_hidden_states);
  const std::size_t n = down_blocks_.size();
  const std::size_t branch_up = n - 1 - branch.block;  // up_blocks_ index of the branch's level
  const std::size_t first_layer = up_blocks_[branch_up]->num_resnets() - 1 - branch.layer;
  auto h = conv_in_->forward(sample);
  std::vector<torch::Tensor> skips{h};
  for (std::size_t i = 0; i < n && (full || i <= branch.block); ++i)
    h = down_blocks_[i]->forward(h, temb, context, skips, full || i < branch.block ? SIZE_MAX : branch.layer);
  if (full) h = mid_block_->forward(h, temb, context);

  const std::int64_t factor = std::int64_t(1) << (n - 1);
  const bool explicit_sizes = sample.size(2) % factor != 0 || sample.size(3) % factor != 0;
  if (!full) h = features.hidden;
  for (std::size_t i = full ? 0 : branch_up; i < n; ++i) {
    const bool at_branch = i == branch_up;
    const std::size_t k = up_blocks_[i]->num_resnets() - (at_branch && !full ? first_layer : 0);
    if (skips.size() < k) fail("unet: internal skip bookkeeping mismatch");
    std::vector<torch::Tensor> mine(skips.end() - static_cast<std::ptrdiff_t>(k), skips.end());
    skips.resize(skips.size() - k);
    std::vector<std::int64_t> size;
    if (i + 1 < n && explicit_sizes && !skips.empty()) size = {skips.back().size(2), skips.back().size(3)};
    h = up_blocks_[i]->forward(h, temb, context, std::move(mine), size, at_branch && !full ? first_layer : 0,
                               first_layer, at_branch && full ? &features.hidden : nullptr);
  }
  h = conv_norm_out_->forward(h);
  return conv_out_->forward(at::silu(h));
}

UNet2DConditionModel load_unet(const std::string& dir, c10::ScalarType dtype, const c10::Device& device,
                               std::int64_t required_in_channels) {
  const std::string config_path = dir + "/config.json";
  const json j = read_component_config(dir);
  require_class_name(j, config_path, "UNet2DConditionModel");
  const UNetConfig config = UNetConfig::from_json(j, config_path);
  if (required_in_channels > 0 && config.in_channels != required_in_channels) {
    const std::string kind = required_in_channels == 5   ? "a depth UNet (5 input channels: latents + depth)"
                             : required_in_channels == 9 ? "an inpainting UNet (9 input channels: latents + mask + "
                                                           "masked-image latents)"
                                                         : "a UNet with " + std::to_string(required_in_channels) +
                                                               " input channels";
    fail_file(config_path, "in_channels is " + std::to_string(config.in_channels) + ", but " + kind + " is required");
  }
  const std::string weights = find_weights_file(dir, "diffusion_pytorch_model");
  auto file = SafetensorsFile::open(weights);
  UNet2DConditionModel model(config, LayerAlloc{dtype});
  load_weights(*model, *file, dtype);
  model->eval();
  if (!device.is_cpu()) model->to(device);
  return model;
}

}  // namespace texture::diffusion
