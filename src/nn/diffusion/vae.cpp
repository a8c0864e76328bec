#include "nn/diffusion/vae.h"

#include <regex>

#include <ATen/ATen.h>
#include <torch/nn/modules/container/modulelist.h>

#include "core/error.h"
#include "nn/diffusion/attention.h"
#include "nn/diffusion/blocks.h"
#include "nn/diffusion/weights.h"

namespace texture::diffusion {
namespace {
using json = nlohmann::json;

std::int64_t get_int(const json& j, const char* key, std::int64_t def, const std::string& path) {
  if (!j.contains(key) || j[key].is_null()) return def;
  if (!j[key].is_number_integer()) fail_file(path, std::string(key) + " must be an integer");
  return j[key].get<std::int64_t>();
}

// VAE GroupNorms all use eps 1e-6 (diffusers Encoder / Decoder / UNetMidBlock2D defaults).
constexpr double kVaeNormEps = 1e-6;

}  // namespace

VAEConfig VAEConfig::from_json(const json& j, const std::string& path) {
  VAEConfig c;
  c.in_channels = get_int(j, "in_channels", 3, path);
  c.out_channels = get_int(j, "out_channels", 3, path);
  c.latent_channels = get_int(j, "latent_channels", 4, path);
  c.layers_per_block = get_int(j, "layers_per_block", 1, path);
  c.norm_num_groups = get_int(j, "norm_num_groups", 32, path);
  c.sample_size = get_int(j, "sample_size", 512, path);
  if (j.contains("scaling_factor") && !j["scaling_factor"].is_null()) {
    if (!j["scaling_factor"].is_number()) fail_file(path, "scaling_factor must be a number");
    c.scaling_factor = j["scaling_factor"].get<double>();
  }
  if (j.contains("force_upcast") && j["force_upcast"].is_boolean()) c.force_upcast = j["force_upcast"].get<bool>();
  if (!j.contains("block_out_channels") || !j["block_out_channels"].is_array() || j["block_out_channels"].empty())
    fail_file(path, "block_out_channels must be a non-empty list");
  for (const auto& v : j["block_out_channels"]) {
    if (!v.is_number_integer() || v.get<std::int64_t>() <= 0 || v.get<std::int64_t>() % c.norm_num_groups != 0)
      fail_file(path, "block_out_channels must hold positive multiples of norm_num_groups");
    c.block_out_channels.push_back(v.get<std::int64_t>());
  }
  const auto n = c.block_out_channels.size();
  for (const char* key : {"down_block_types", "up_block_types"}) {
    if (!j.contains(key)) continue;
    const char* expected = std::string(key) == "down_block_types" ? "DownEncoderBlock2D" : "UpDecoderBlock2D";
    if (!j[key].is_array() || j[key].size() != n) fail_file(path, std::string(key) + " must have one entry per block");
    for (const auto& t : j[key])
      if (t != expected) fail_file(path, std::string(key) + " entry " + t.dump() + " is not supported");
  }
  if (j.contains("act_fn") && j["act_fn"] != "silu") fail_file(path, "act_fn " + j["act_fn"].dump() + " is not supported");
  if (c.in_channels <= 0 || c.out_channels <= 0 || c.latent_channels <= 0 || c.layers_per_block <= 0)
    fail_file(path, "channel counts and layers_per_block must be positive");
  return c;
}

json VAEConfig::to_json() const {
  json j;
  j["_class_name"] = "AutoencoderKL";
  j["_diffusers_version"] = "0.25.0";
  j["act_fn"] = "silu";
  j["block_out_channels"] = block_out_channels;
  j["down_block_types"] = std::vector<std::string>(block_out_channels.size(), "DownEncoderBlock2D");
  j["force_upcast"] = force_upcast;
  j["in_channels"] = in_channels;
  j["latent_channels"] = latent_channels;
  j["layers_per_block"] = layers_per_block;
  j["norm_num_groups"] = norm_num_groups;
  j["out_channels"] = out_channels;
  j["sample_size"] = sample_size;
  j["scaling_factor"] = scaling_factor;
  j["up_block_types"] = std::vector<std::string>(block_out_channels.size(), "UpDecoderBlock2D");
  return j;
}

namespace vae_detail {

ResnetOptions vae_resnet(const VAEConfig& c, std::int64_t in, std::int64_t out, LayerAlloc a) {
  ResnetOptions o;
  o.in_channels = in;
  o.out_channels = out;
  o.groups = c.norm_num_groups;
  o.eps = kVaeNormEps;
  o.alloc = a;
  return o;
}

// UNetMidBlock2D: resnet, one-head self-attention over all pixels (with its own GroupNorm and
// residual), resnet.
class MidBlockImpl : public torch::nn::Module {
 public:
  MidBlockImpl(const VAEConfig& c, LayerAlloc a) {
    const auto ch = c.block_out_channels.back();
    resnets = register_module("resnets", torch::nn::ModuleList());
    attentions = register_module("attentions", torch::nn::ModuleList());
    r0 = ResnetBlock2D(vae_resnet(c, ch, ch, a));
    r1 = ResnetBlock2D(vae_resnet(c, ch, ch, a));
    AttentionOptions o;
    o.query_dim = ch;
    o.heads = 1;
    o.dim_head = ch;
    o.qkv_bias = true;
    o.upcast_softmax = true;
    o.group_norm_groups = c.norm_num_groups;
    o.group_norm_eps = kVaeNormEps;
    o.residual_connection = true;
    o.alloc = a;
    attn = Attention(o);
    resnets->push_back(r0);
    resnets->push_back(r1);
    attentions->push_back(attn);
  }
  torch::Tensor forward(torch::Tensor h) { return r1->forward(attn->forward(r0->forward(h))); }
  torch::nn::ModuleList resnets{nullptr}, attentions{nullptr};
  ResnetBlock2D r0{nullptr}, r1{nullptr};
  Attention attn{nullptr};
};
TORCH_MODULE(MidBlock);

// DownEncoderBlock2D / UpDecoderBlock2D: resnets then an optional resampler.
class ResampleBlockImpl : public torch::nn::Module {
 public:
  ResampleBlockImpl(const VAEConfig& c, std::int64_t in, std::int64_t out, std::int64_t layers, int resample,
                    LayerAlloc a) {
    resnets = register_module("resnets", torch::nn::ModuleList());
    for (std::int64_t l = 0; l < layers; ++l) {
      auto r = ResnetBlock2D(vae_resnet(c, l == 0 ? in : out, out, a));
      resnets->push_back(r);
      resnet_list.push_back(r);
    }
    if (resample < 0) {
      downsamplers = register_module("downsamplers", torch::nn::ModuleList());
      down = Downsample2D(out, /*padding=*/0, a);
      downsamplers->push_back(down);
    } else if (resample > 0) {
      upsamplers = register_module("upsamplers", torch::nn::ModuleList());
      up = Upsample2D(out, a);
      upsamplers->push_back(up);
    }
  }
  torch::Tensor forward(torch::Tensor h) {
    for (auto& r : resnet_list) h = r->forward(h);
    if (down) h = down->forward(h);
    if (up) h = up->forward(h);
    return h;
  }
  torch::nn::ModuleList resnets{nullptr}, downsamplers{nullptr}, upsamplers{nullptr};
  std::vector<ResnetBlock2D> resnet_list;
  Downsample2D down{nullptr};
  Upsample2D up{nullptr};
};
TORCH_MODULE(ResampleBlock);

using Capture = std::map<std::string, torch::Tensor>*;
void capture(Capture sink, const std::string& name, const torch::Tensor& t) {
  if (sink) (*sink)[name] = t.detach().clone();
}

class EncoderImpl : public torch::nn::Module {
 public:
  EncoderImpl(const VAEConfig& c, LayerAlloc a) {
    const auto& boc = c.block_out_channels;
    conv_in = register_module("conv_in", Conv2d(c.in_channels, boc[0], 3, 1, 1, true, a));
    down_blocks = register_module("down_blocks", torch::nn::ModuleList());
    std::int64_t out = boc[0];
    for (std::size_t i = 0; i < boc.size(); ++i) {
      const auto in = out;
      out = boc[i];
      auto b = ResampleBlock(c, in, out, c.layers_per_block, i + 1 < boc.size() ? -1 : 0, a);
      down_blocks->push_back(b);
      blocks.push_back(b);
    }
    mid_block = register_module("mid_block", MidBlock(c, a));
    conv_norm_out = register_module("conv_norm_out", GroupNorm(c.norm_num_groups, boc.back(), kVaeNormEps, a));
    conv_out = register_module("conv_out", Conv2d(boc.back(), 2 * c.latent_channels, 3, 1, 1, true, a));
  }
  torch::Tensor forward(const torch::Tensor& x, Capture sink) {
    auto h = conv_in->forward(x);
    for (std::size_t i = 0; i < blocks.size(); ++i) {
      h = blocks[i]->forward(h);
      capture(sink, "encoder.down_blocks." + std::to_string(i), h);
    }
    h = mid_block->forward(h);
    capture(sink, "encoder.mid_block", h);
    h = conv_out->forward(at::silu(conv_norm_out->forward(h)));
    capture(sink, "encoder.conv_out", h);
    return h;
  }
  Conv2d conv_in{nullptr}, conv_out{nullptr};
  torch::nn::ModuleList down_blocks{nullptr};
  std::vector<ResampleBlock> blocks;
  MidBlock mid_block{nullptr};
  GroupNorm conv_norm_out{nullptr};
};

class DecoderImpl : public torch::nn::Module {
 public:
  DecoderImpl(const VAEConfig& c, LayerAlloc a) {
    std::vector<std::int64_t> rboc(c.block_out_channels.rbegin(), c.block_out_channels.rend());
    conv_in = register_module("conv_in", Conv2d(c.latent_channels, rboc[0], 3, 1, 1, true, a));
    mid_block = register_module("mid_block", MidBlock(c, a));
    up_blocks = register_module("up_blocks", torch::nn::ModuleList());
    std::int64_t out = rboc[0];
    for (std::size_t i = 0; i < rboc.size(); ++i) {
      const auto prev = out;
      out = rboc[i];
      auto b = ResampleBlock(c, prev, out, c.layers_per_block + 1, i + 1 < rboc.size() ? 1 : 0, a);
      up_blocks->push_back(b);
      blocks.push_back(b);
    }
    conv_norm_out = register_module("conv_norm_out", GroupNorm(c.norm_num_groups, rboc.back(), kVaeNormEps, a));
    conv_out = register_module("conv_out", Conv2d(rboc.back(), c.out_channels, 3, 1, 1, true, a));
  }
  torch::Tensor forward(const torch::Tensor& z, Capture sink) {
    auto h = conv_in->forward(z);
    capture(sink, "decoder.conv_in", h);
    h = mid_block->forward(h);
    capture(sink, "decoder.mid_block", h);
    for (std::size_t i = 0; i < blocks.size(); ++i) {
      h = blocks[i]->forward(h);
      capture(sink, "decoder.up_blocks." + std::to_string(i), h);
    }
    return conv_out->forward(at::silu(conv_norm_out->forward(h)));
  }
  Conv2d conv_in{nullptr}, conv_out{nullptr};
  MidBlock mid_block{nullptr};
  torch::nn::ModuleList up_blocks{nullptr};
  std::vector<ResampleBlock> blocks;
  GroupNorm conv_norm_out{nullptr};
};

}  // namespace vae_detail

AutoencoderKLImpl::AutoencoderKLImpl(const VAEConfig& config, LayerAlloc a) : config_(config) {
  encoder_ = register_module("encoder", std::make_shared<vae_detail::EncoderImpl>(config_, a));
  decoder_ = register_module("decoder", std::make_shared<vae_detail::DecoderImpl>(config_, a));
  const auto L = config_.latent_channels;
  quant_conv_ = register_module("quant_conv", Conv2d(2 * L, 2 * L, 1, 1, 0, true, a));
  post_quant_conv_ = register_module("post_quant_conv", Conv2d(L, L, 1, 1, 0, true, a));
}

std::int64_t AutoencoderKLImpl::downsample_factor() const {
  return std::int64_t(1) << (config_.block_out_channels.size() - 1);
}

Posterior AutoencoderKLImpl::encode(const torch::Tensor& x) {
  const auto f = downsample_factor();
  if (x.dim() != 4 || x.size(1) != config_.in_channels || x.size(2) % f != 0 || x.size(3) % f != 0)
    fail("vae encode: image must be [B, " + std::to_string(config_.in_channels) + ", H, W] with H, W multiples of " +
         std::to_string(f));
  Posterior p;
  auto h = encoder_->forward(x, capture_);
  p.moments = quant_conv_->forward(h);
  vae_detail::capture(capture_, "quant_conv", p.moments);
  auto halves = p.moments.chunk(2, 1);
  p.mean = halves[0];
  p.logvar = at::clamp(halves[1], -30.0, 20.0);
  p.std = at::exp(0.5 * p.logvar);
  return p;
}

torch::Tensor AutoencoderKLImpl::decode(const torch::Tensor& z) {
  if (z.dim() != 4 || z.size(1) != config_.latent_channels)
    fail("vae decode: latents must be [B, " + std::to_string(config_.latent_channels) + ", h, w]");
  auto h = post_quant_conv_->forward(z);
  vae_detail::capture(capture_, "post_quant_conv", h);
  return decoder_->forward(h, capture_);
}

std::string vae_legacy_name(const std::string& name) {
  // Only the mid-block attentions were renamed between diffusers versions / LDM exports.
  static const std::regex attention(R"(^(.*mid_block\.attentions\.\d+\.)(query|key|value|proj_attn|q|k|v|proj_out|norm)\.(weight|bias)$)");
  std::smatch m;
  if (!std::regex_match(name, m, attention)) return name;
  const std::string part = m[2];
  std::string now;
  if (part == "query" || part == "q") now = "to_q";
  else if (part == "key" || part == "k") now = "to_k";
  else if (part == "value" || part == "v") now = "to_v";
  else if (part == "proj_attn" || part == "proj_out") now = "to_out.0";
  else now = "group_norm";
  return m[1].str() + now + "." + m[3].str();
}

AutoencoderKL load_vae(const std::string& dir, c10::ScalarType dtype, const c10::Device& device) {
  const std::string config_path = dir + "/config.json";
  const json j = read_component_config(dir);
  require_class_name(j, config_path, "AutoencoderKL");
  const VAEConfig config = VAEConfig::from_json(j, config_path);
  auto file = SafetensorsFile::open(find_weights_file(dir, "diffusion_pytorch_model"));
  AutoencoderKL model(config, LayerAlloc{dtype});
  load_weights(*model, *file, dtype, vae_legacy_name);
  model->eval();
  if (!device.is_cpu()) model->to(device);
  return model;
}

}  // namespace texture::diffusion
