#include "nn/diffusion/tiny_autoencoder.h"

#include <filesystem>

#include <ATen/ATen.h>
#include <torch/nn/modules/container/modulelist.h>
#include <torch/utils.h>

#include "core/error.h"
#include "core/file_util.h"
#include "nn/diffusion/tiny_model.h"
#include "nn/diffusion/weights.h"

namespace texture::diffusion {
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace tiny_vae_detail {

// A ReLU or Upsample entry of diffusers' nn.Sequential: no parameters, but it takes an index.
class PlaceholderImpl : public torch::nn::Module {};
TORCH_MODULE(Placeholder);

// AutoencoderTinyBlock: relu(conv(x) + skip(x)), conv = conv3x3, relu, conv3x3, relu, conv3x3.
class TinyBlockImpl : public torch::nn::Module {
 public:
  TinyBlockImpl(std::int64_t in, std::int64_t out, LayerAlloc a) {
    conv_list_ = register_module("conv", torch::nn::ModuleList());
    for (int k = 0; k < 3; ++k) {
      convs_[k] = Conv2d(k == 0 ? in : out, out, 3, 1, 1, true, a);
      conv_list_->push_back(convs_[k]);
      if (k < 2) conv_list_->push_back(Placeholder());
    }
    if (in != out) skip_ = register_module("skip", Conv2d(in, out, 1, 1, 0, false, a));
  }
  torch::Tensor forward(const torch::Tensor& x) {
    auto h = at::relu(convs_[0]->forward(x));
    h = at::relu(convs_[1]->forward(h));
    h = convs_[2]->forward(h);
    return at::relu(h + (skip_ ? skip_->forward(x) : x));
  }

 private:
  torch::nn::ModuleList conv_list_{nullptr};
  Conv2d convs_[3] = {Conv2d{nullptr}, Conv2d{nullptr}, Conv2d{nullptr}};
  Conv2d skip_{nullptr};
};
TORCH_MODULE(TinyBlock);

// EncoderTiny / DecoderTiny: one nn.Sequential named `layers`.
class LayerStackImpl : public torch::nn::Module {
 public:
  LayerStackImpl() { layers_ = register_module("layers", torch::nn::ModuleList()); }
  void conv(std::int64_t in, std::int64_t out, std::int64_t stride, bool bias, LayerAlloc a) {
    Step s;
    s.conv = Conv2d(in, out, 3, stride, 1, bias, a);
    layers_->push_back(s.conv);
    steps_.push_back(s);
  }
  void block(std::int64_t channels, LayerAlloc a) {
    Step s;
    s.block = TinyBlock(channels, channels, a);
    layers_->push_back(s.block);
    steps_.push_back(s);
  }
  void relu() {
    layers_->push_back(Placeholder());
    steps_.push_back(Step{});
  }
  void upsample(std::int64_t factor) {
    Step s;
    s.upsample = factor;
    layers_->push_back(Placeholder());
    steps_.push_back(s);
  }
  torch::Tensor forward(torch::Tensor x) {
    for (auto& s : steps_) {
      if (s.conv)
        x = s.conv->forward(x);
      else if (s.block)
        x = s.block->forward(x);
      else if (s.upsample > 0)  // nn.Upsample(scale_factor), mode nearest
        x = at::upsample_nearest2d(x, {x.size(2) * s.upsample, x.size(3) * s.upsample});
      else
        x = at::relu(x);
    }
    return x;
  }

 private:
  struct Step {
    Conv2d conv{nullptr};
    TinyBlock block{nullptr};
    std::int64_t upsample = 0;
  };
  torch::nn::ModuleList layers_{nullptr};
  std::vector<Step> steps_;
};

}  // namespace tiny_vae_detail

namespace {

std::vector<std::int64_t> positive_list(const json& j, const char* key, const std::vector<std::int64_t>& def,
                                        const std::string& path) {
  if (!j.contains(key) || j[key].is_null()) return def;
  if (!j[key].is_array() || j[key].empty()) fail_file(path, std::string(key) + " must be a non-empty list");
  std::vector<std::int64_t> r;
  for (const auto& v : j[key]) {
    if (!v.is_number_integer() || v.get<std::int64_t>() <= 0)
      fail_file(path, std::string(key) + " must hold positive integers");
    r.push_back(v.get<std::int64_t>());
  }
  return r;
}

std::int64_t positive_int(const json& j, const char* key, std::int64_t def, const std::string& path) {
  if (!j.contains(key) || j[key].is_null()) return def;
  if (!j[key].is_number_integer() || j[key].get<std::int64_t>() <= 0)
    fail_file(path, std::string(key) + " must be a positive integer");
  return j[key].get<std::int64_t>();
}

double number(const json& j, const char* key, double def, const std::string& path) {
  if (!j.contains(key) || j[key].is_null()) return def;
  if (!j[key].is_number()) fail_file(path, std::string(key) + " must be a number");
  return j[key].get<double>();
}

}  // namespace

TinyAutoencoderConfig TinyAutoencoderConfig::from_json(const json& j, const std::string& path) {
  TinyAutoencoderConfig c;
  c.in_channels = positive_int(j, "in_channels", 3, path);
  c.out_channels = positive_int(j, "out_channels", 3, path);
  c.latent_channels = positive_int(j, "latent_channels", 4, path);
  c.encoder_block_out_channels = positive_list(j, "encoder_block_out_channels", c.encoder_block_out_channels, path);
  c.decoder_block_out_channels = positive_list(j, "decoder_block_out_channels", c.decoder_block_out_channels, path);
  c.num_encoder_blocks = positive_list(j, "num_encoder_blocks", c.num_encoder_blocks, path);
  c.num_decoder_blocks = positive_list(j, "num_decoder_blocks", c.num_decoder_blocks, path);
  c.upsampling_scaling_factor = positive_int(j, "upsampling_scaling_factor", 2, path);
  c.scaling_factor = number(j, "scaling_factor", 1.0, path);
  c.latent_magnitude = number(j, "latent_magnitude", 3, path);
  c.latent_shift = number(j, "latent_shift", 0.5, path);
  if (j.contains("act_fn") && j["act_fn"] != "relu")
    fail_file(path, "act_fn " + j["act_fn"].dump() + " is not supported");
  if (c.encoder_block_out_channels.size() != c.num_encoder_blocks.size() ||
      c.decoder_block_out_channels.size() != c.num_decoder_blocks.size())
    fail_file(path, "each *_block_out_channels must have one entry per num_*_blocks entry");
  // Within a level the blocks keep the channel count; diffusers has no conv between levels of
  // different widths in the encoder, so they must be equal there (the published config is).
  for (std::size_t i = 1; i < c.encoder_block_out_channels.size(); ++i)
    if (c.encoder_block_out_channels[i] != c.encoder_block_out_channels[i - 1])
      fail_file(path, "encoder_block_out_channels must all be equal");
  for (std::size_t i = 1; i < c.decoder_block_out_channels.size(); ++i)
    if (c.decoder_block_out_channels[i] != c.decoder_block_out_channels[i - 1])
      fail_file(path, "decoder_block_out_channels must all be equal");
  if (c.scaling_factor <= 0) fail_file(path, "scaling_factor must be positive");
  return c;
}

json TinyAutoencoderConfig::to_json() const {
  json j;
  j["_class_name"] = "AutoencoderTiny";
  j["_diffusers_version"] = "0.25.0";
  j["act_fn"] = "relu";
  j["block_out_channels"] = decoder_block_out_channels;
  j["decoder_block_out_channels"] = decoder_block_out_channels;
  j["encoder_block_out_channels"] = encoder_block_out_channels;
  j["force_upcast"] = false;
  j["in_channels"] = in_channels;
  j["latent_channels"] = latent_channels;
  j["latent_magnitude"] = latent_magnitude;
  j["latent_shift"] = latent_shift;
  j["num_decoder_blocks"] = num_decoder_blocks;
  j["num_encoder_blocks"] = num_encoder_blocks;
  j["out_channels"] = out_channels;
  j["scaling_factor"] = scaling_factor;
  j["upsampling_scaling_factor"] = upsampling_scaling_factor;
  return j;
}

TinyAutoencoderImpl::TinyAutoencoderImpl(const TinyAutoencoderConfig& config, LayerAlloc a) : config_(config) {
  using tiny_vae_detail::LayerStackImpl;
  const auto& c = config_;
  encoder_ = register_module("encoder", std::make_shared<LayerStackImpl>());
  for (std::size_t i = 0; i < c.num_encoder_blocks.size(); ++i) {
    const auto ch = c.encoder_block_out_channels[i];
    if (i == 0)
      encoder_->conv(c.in_channels, ch, 1, true, a);
    else
      encoder_->conv(ch, ch, 2, false, a);
    for (std::int64_t b = 0; b < c.num_encoder_blocks[i]; ++b) encoder_->block(ch, a);
  }
  encoder_->conv(c.encoder_block_out_channels.back(), c.latent_channels, 1, true, a);

  decoder_ = register_module("decoder", std::make_shared<LayerStackImpl>());
  decoder_->conv(c.latent_channels, c.decoder_block_out_channels[0], 1, true, a);
  decoder_->relu();
  for (std::size_t i = 0; i < c.num_decoder_blocks.size(); ++i) {
    const bool last = i + 1 == c.num_decoder_blocks.size();
    const auto ch = c.decoder_block_out_channels[i];
    for (std::int64_t b = 0; b < c.num_decoder_blocks[i]; ++b) decoder_->block(ch, a);
    if (!last) decoder_->upsample(c.upsampling_scaling_factor);
    decoder_->conv(ch, last ? c.out_channels : ch, 1, last, a);
  }
}

std::int64_t TinyAutoencoderImpl::downsample_factor() const {
  return std::int64_t(1) << (config_.num_encoder_blocks.size() - 1);
}

torch::Tensor TinyAutoencoderImpl::encode(const torch::Tensor& x) {
  if (x.dim() != 4 || x.size(1) != config_.in_channels)
    fail("tiny autoencoder: the image must be [B, " + std::to_string(config_.in_channels) + ", H, W]");
  // TAESD works on [0, 1] images.
  return encoder_->forward(x.add(1).div(2));
}

torch::Tensor TinyAutoencoderImpl::decode(const torch::Tensor& z) {
  if (z.dim() != 4 || z.size(1) != config_.latent_channels)
    fail("tiny autoencoder: the latents must be [B, " + std::to_string(config_.latent_channels) + ", h, w]");
  // DecoderTiny clamps the latents softly to +-3, then maps its [0, 1] output to [-1, 1].
  const auto x = at::tanh(z / 3) * 3;
  return decoder_->forward(x).mul(2).sub(1);
}

namespace {
std::pair<c10::ScalarType, c10::Device> placement(const torch::nn::Module& m) {
  const auto& p = m.parameters();
  if (p.empty()) return {at::kFloat, at::Device(at::kCPU)};
  return {p.front().scalar_type(), p.front().device()};
}
}  // namespace

torch::Tensor encode_tiny_latents(TinyAutoencoderImpl& vae, const torch::Tensor& image01,
                                  std::map<std::string, torch::Tensor>* intermediates) {
  const auto [dtype, device] = placement(vae);
  const torch::Tensor x = 2 * image01.to(at::kFloat) - 1;
  if (intermediates) (*intermediates)["image_pm1"] = x;
  return vae.encode(x.to(device, dtype)).to(at::kCPU, at::kFloat) * vae.scaling_factor();
}

torch::Tensor decode_tiny_latents(TinyAutoencoderImpl& vae, const torch::Tensor& latents) {
  const auto [dtype, device] = placement(vae);
  return vae.decode((latents.to(at::kFloat) / vae.scaling_factor()).to(device, dtype)).to(at::kCPU, at::kFloat);
}

TinyAutoencoder load_tiny_autoencoder(const std::string& dir, c10::ScalarType dtype, const c10::Device& device) {
  const std::string config_path = dir + "/config.json";
  const json j = read_component_config(dir);
  require_class_name(j, config_path, "AutoencoderTiny");
  const auto config = TinyAutoencoderConfig::from_json(j, config_path);
  auto file = SafetensorsFile::open(find_weights_file(dir, "diffusion_pytorch_model"));
  TinyAutoencoder model(config, LayerAlloc{dtype});
  load_weights(*model, *file, dtype);
  model->eval();
  if (!device.is_cpu()) model->to(device);
  return model;
}

TinyAutoencoderConfig random_tiny_autoencoder_config(bool full_size) {
  TinyAutoencoderConfig c;  // the defaults are TAESD's published config
  if (!full_size) c.encoder_block_out_channels = c.decoder_block_out_channels = {8, 8, 8, 8};
  return c;
}

void make_random_tiny_autoencoder(const std::string& out_dir, bool full_size, std::uint64_t seed) {
  const auto c = random_tiny_autoencoder_config(full_size);
  TinyAutoencoder m(c, LayerAlloc{c10::kFloat});
  init_random_weights(*m, seed);
  finish_random_init(*m, seed);
  fs::create_directories(out_dir);
  write_text_atomically(fs::path(out_dir) / "config.json", c.to_json().dump(2) + "\n");
  save_weights(*m, (fs::path(out_dir) / "diffusion_pytorch_model.safetensors").string(),
               full_size ? DType::F16 : DType::F32);
}

}  // namespace texture::diffusion
