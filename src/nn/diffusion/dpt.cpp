#include "nn/diffusion/dpt.h"

#include <algorithm>
#include <cmath>

#include <ATen/ATen.h>
#include <torch/utils.h>

#include "core/error.h"
#include "nn/diffusion/attention.h"
#include "nn/diffusion/module_tree.h"
#include "nn/diffusion/vision_layers.h"
#include "nn/diffusion/weights.h"
#include "io/safetensors.h"

namespace texture::diffusion {
namespace {
using json = nlohmann::json;

// In place: the argument is always a fresh temporary.
torch::Tensor relu_inplace(torch::Tensor x) { return x.relu_(); }

std::int64_t get_int(const json& j, const char* key, std::int64_t def, const std::string& path) {
  if (!j.contains(key) || j[key].is_null()) return def;
  if (!j[key].is_number_integer()) fail_file(path, std::string(key) + " must be an integer");
  return j[key].get<std::int64_t>();
}
double get_number(const json& j, const char* key, double def, const std::string& path) {
  if (!j.contains(key) || j[key].is_null()) return def;
  if (!j[key].is_number()) fail_file(path, std::string(key) + " must be a number");
  return j[key].get<double>();
}
bool get_bool(const json& j, const char* key, bool def, const std::string& path) {
  if (!j.contains(key) || j[key].is_null()) return def;
  if (!j[key].is_boolean()) fail_file(path, std::string(key) + " must be true or false");
  return j[key].get<bool>();
}
template <class T>
std::vector<T> get_list(const json& j, const char* key, const std::string& path, bool required) {
  if (!j.contains(key) || j[key].is_null()) {
    if (required) fail_file(path, std::string(key) + " is missing");
    return {};
  }
  if (!j[key].is_array()) fail_file(path, std::string(key) + " must be a list");
  std::vector<T> out;
  for (const auto& v : j[key]) {
    if (!v.is_number()) fail_file(path, std::string(key) + " must hold numbers");
    out.push_back(v.get<T>());
  }
  return out;
}

// transformers' make_div: channel counts rounded to multiples of 8.
std::int64_t make_div(double value, std::int64_t divisor = 8) {
  std::int64_t v = std::max(divisor, static_cast<std::int64_t>(value + divisor / 2.0) / divisor * divisor);
  if (double(v) < 0.9 * value) v += divisor;
  return v;
}

// TF "SAME" padding of a strided layer, as BiT's DynamicPad2d: the total is split with the
// extra pixel at the bottom / right.
torch::Tensor pad_same(const torch::Tensor& x, std::int64_t kernel, std::int64_t stride) {
  auto amount = [&](std::int64_t n) {
    return std::max<std::int64_t>((((n + stride - 1) / stride) - 1) * stride + kernel - n, 0);
  };
  const auto ph = amount(x.size(2)), pw = amount(x.size(3));
  if (ph == 0 && pw == 0) return x;
  return at::constant_pad_nd(x, {pw / 2, pw - pw / 2, ph / 2, ph - ph / 2}, 0.0);
}

}  // namespace

DPTConfig DPTConfig::from_json(const json& j, const std::string& path) {
  if (!j.is_object()) fail_file(path, "is not a JSON object");
  if (j.value("model_type", std::string()) != "dpt")
    fail_file(path, "is not a DPT config (model_type " + (j.contains("model_type") ? j["model_type"].dump() : "missing") +
                        ", expected \"dpt\")");
  DPTConfig c;
  c.raw = j;
  c.hidden_size = get_int(j, "hidden_size", 768, path);
  c.num_hidden_layers = get_int(j, "num_hidden_layers", 12, path);
  c.num_attention_heads = get_int(j, "num_attention_heads", 12, path);
  c.intermediate_size = get_int(j, "intermediate_size", 3072, path);
  c.layer_norm_eps = get_number(j, "layer_norm_eps", 1e-12, path);
  c.image_size = get_int(j, "image_size", 384, path);
  c.patch_size = get_int(j, "patch_size", 16, path);
  c.num_channels = get_int(j, "num_channels", 3, path);
  c.qkv_bias = get_bool(j, "qkv_bias", true, path);
  c.is_hybrid = get_bool(j, "is_hybrid", false, path);
  c.backbone_out_indices = get_list<std::int64_t>(j, "backbone_out_indices", path, true);
  c.neck_hidden_sizes = get_list<std::int64_t>(j, "neck_hidden_sizes", path, true);
  c.reassemble_factors = get_list<double>(j, "reassemble_factors", path, true);
  c.neck_ignore_stages = get_list<std::int64_t>(j, "neck_ignore_stages", path, false);
  c.readout_type = j.value("readout_type", std::string("project"));
  c.fusion_hidden_size = get_int(j, "fusion_hidden_size", 256, path);
  c.head_in_index = get_int(j, "head_in_index", -1, path);
  c.use_batch_norm_in_fusion_residual = get_bool(j, "use_batch_norm_in_fusion_residual", false, path);
  if (j.contains("hidden_act") && j["hidden_act"] != "gelu")
    fail_file(path, "hidden_act " + j["hidden_act"].dump() + " is not supported (gelu only)");
  if (c.readout_type != "project" && c.readout_type != "add" && c.readout_type != "ignore")
    fail_file(path, "readout_type \"" + c.readout_type + "\" is not one of project, add, ignore");
  if (c.hidden_size <= 0 || c.num_attention_heads <= 0 || c.hidden_size % c.num_attention_heads != 0)
    fail_file(path, "hidden_size must be a positive multiple of num_attention_heads");
  if (c.num_hidden_layers <= 0 || c.patch_size <= 0 || c.image_size < c.patch_size || c.fusion_hidden_size < 2)
    fail_file(path, "num_hidden_layers, patch_size, image_size and fusion_hidden_size must be positive");
  const auto n = c.neck_hidden_sizes.size();
  if (n == 0 || c.reassemble_factors.size() != n || c.backbone_out_indices.size() != n)
    fail_file(path, "neck_hidden_sizes, reassemble_factors and backbone_out_indices must have the same length");
  for (auto i : c.backbone_out_indices)
    if (i < 0 || i >= c.num_hidden_layers) fail_file(path, "backbone_out_indices must name encoder layers");
  for (double f : c.reassemble_factors) {
    const bool ok = f >= 1 ? f == std::floor(f) : std::abs(1.0 / f - std::round(1.0 / f)) < 1e-9;
    if (f <= 0 || !ok) fail_file(path, "reassemble_factors must be integers or 1/integers");
  }
  if (c.head_in_index < -static_cast<std::int64_t>(n) || c.head_in_index >= static_cast<std::int64_t>(n))
    fail_file(path, "head_in_index is out of range");
  if (c.is_hybrid) {
    if (c.readout_type != "project") fail_file(path, "a hybrid DPT needs readout_type \"project\"");
    if (n != 4) fail_file(path, "a hybrid DPT has 4 neck stages");
    if (!j.contains("backbone_config") || !j["backbone_config"].is_object())
      fail_file(path, "a hybrid DPT needs a backbone_config");
    const json& b = j["backbone_config"];
    auto& bb = c.backbone;
    bb.num_channels = get_int(b, "num_channels", 3, path);
    bb.embedding_size = get_int(b, "embedding_size", 64, path);
    bb.num_groups = get_int(b, "num_groups", 32, path);
    bb.output_stride = get_int(b, "output_stride", 32, path);
    bb.width_factor = get_number(b, "width_factor", 1, path);
    bb.depths = get_list<std::int64_t>(b, "depths", path, true);
    bb.hidden_sizes = get_list<std::int64_t>(b, "hidden_sizes", path, true);
    const std::string layer_type = b.value("layer_type", std::string("preactivation"));
    if (layer_type != "bottleneck")
      fail_file(path, "backbone_config.layer_type \"" + layer_type + "\" is not supported (bottleneck only)");
    if (b.contains("hidden_act") && b["hidden_act"] != "relu")
      fail_file(path, "backbone_config.hidden_act must be relu");
    std::string padding = b.contains("global_padding") && b["global_padding"].is_string()
                              ? b["global_padding"].get<std::string>()
                              : std::string();
    std::transform(padding.begin(), padding.end(), padding.begin(), ::toupper);
    if (!padding.empty() && padding != "SAME") fail_file(path, "backbone_config.global_padding must be SAME or null");
    bb.same_padding = padding == "SAME";
    bb.dynamic_pool_pad = get_bool(b, "embedding_dynamic_padding", false, path);
    if (bb.depths.size() != 3 || bb.hidden_sizes.size() < 3)
      fail_file(path, "backbone_config needs 3 stages (depths) with hidden_sizes");
    bb.hidden_sizes.resize(3);
    if (b.contains("out_features") && b["out_features"].is_array() &&
        b["out_features"] != json::array({"stage1", "stage2", "stage3"}))
      fail_file(path, "backbone_config.out_features must be [stage1, stage2, stage3]");
    std::int64_t stride = 4;  // stem
    for (std::size_t s = 0; s < 3; ++s) {
      const std::int64_t step = s == 0 ? 1 : 2;
      if (stride >= bb.output_stride && step > 1) fail_file(path, "dilated BiT stages (output_stride < 32) are not supported");
      stride *= step;
    }
    if (stride != c.patch_size) fail_file(path, "the BiT backbone's stride must equal patch_size");
  }
  return c;
}

// The typed handles of the submodules, registered under the library's names.
struct DPTForDepthEstimationImpl::Parts {
  struct BitLayer {
    Conv2d conv1{nullptr}, conv2{nullptr}, conv3{nullptr}, down{nullptr};
    GroupNorm norm1{nullptr}, norm2{nullptr}, norm3{nullptr}, down_norm{nullptr};
    std::int64_t stride = 1;
  };
  // hybrid stem
  Conv2d stem_conv{nullptr};
  GroupNorm stem_norm{nullptr};
  std::vector<std::vector<BitLayer>> stages;
  // embeddings
  Conv2d projection{nullptr};  // hybrid: 1x1 from the last stage; plain: the patch embedding
  torch::Tensor cls_token, position_embeddings;
  struct Layer {
    Linear q{nullptr}, k{nullptr}, v{nullptr}, out{nullptr}, fc1{nullptr}, fc2{nullptr};
    LayerNorm before{nullptr}, after{nullptr};
  };
  std::vector<Layer> layers;
  LayerNorm final_norm{nullptr};  // dpt.layernorm: in the checkpoint, unused for depth
  struct Reassemble {
    Conv2d projection{nullptr}, down{nullptr};
    ConvTranspose2d up{nullptr};
    Linear readout{nullptr};
    bool identity = false;
  };
  std::vector<Reassemble> reassemble;
  std::vector<Conv2d> neck_convs;
  struct Residual {
    Conv2d conv1{nullptr}, conv2{nullptr};
    BatchNorm2d bn1{nullptr}, bn2{nullptr};
  };
  struct Fusion {
    Conv2d projection{nullptr};
    Residual res1, res2;
  };
  std::vector<Fusion> fusion;
  Conv2d head0{nullptr}, head2{nullptr}, head4{nullptr};
  std::vector<Conv2d*> standardized;  // the BiT convolutions
};

DPTForDepthEstimationImpl::DPTForDepthEstimationImpl(const DPTConfig& c, LayerAlloc a)
    : config_(c), parts_(std::make_shared<Parts>()) {
  auto& p = *parts_;
  auto& root = *this;
  const auto H = c.hidden_size;
  const auto opts = at::TensorOptions().dtype(a.dtype);
  // BiT convolutions: static symmetric padding only where SAME allows it (stride 1).
  auto bit_conv = [&](const std::string& path, std::int64_t in, std::int64_t out, std::int64_t k, std::int64_t stride) {
    const std::int64_t pad = c.backbone.same_padding && stride > 1 ? 0 : ((stride - 1) + (k - 1)) / 2;
    auto conv = add_module_at(root, path, Conv2d(in, out, k, stride, pad, false, a));
    return conv;
  };
  auto group_norm = [&](const std::string& path, std::int64_t ch) {
    return add_module_at(root, path, GroupNorm(c.backbone.num_groups, ch, 1e-5, a));
  };
  std::int64_t feature_dim = 0;
  if (c.is_hybrid) {
    const auto& bb = c.backbone;
    const std::string bit = "dpt.embeddings.backbone.bit.";
    p.stem_conv = bit_conv(bit + "embedder.convolution", bb.num_channels, bb.embedding_size, 7, 2);
    p.stem_norm = group_norm(bit + "embedder.norm", bb.embedding_size);
    std::int64_t prev = bb.embedding_size;
    for (std::size_t s = 0; s < bb.depths.size(); ++s) {
      const std::int64_t out = make_div(double(bb.hidden_sizes[s]) * bb.width_factor);
      const std::int64_t mid = make_div(double(out) * 0.25);
      std::vector<Parts::BitLayer> stage;
      for (std::int64_t l = 0; l < bb.depths[s]; ++l) {
        const std::string base = bit + "encoder.stages." + std::to_string(s) + ".layers." + std::to_string(l) + ".";
        Parts::BitLayer L;
        L.stride = (l == 0 && s > 0) ? 2 : 1;
        if (l == 0) {
          L.down = bit_conv(base + "downsample.conv", prev, out, 1, L.stride);
          L.down_norm = group_norm(base + "downsample.norm", out);
        }
        L.conv1 = bit_conv(base + "conv1", prev, mid, 1, 1);
        L.norm1 = group_norm(base + "norm1", mid);
        L.conv2 = bit_conv(base + "conv2", mid, mid, 3, L.stride);
        L.norm2 = group_norm(base + "norm2", mid);
        L.conv3 = bit_conv(base + "conv3", mid, out, 1, 1);
        L.norm3 = group_norm(base + "norm3", out);
        stage.push_back(L);
        prev = out;
      }
      p.stages.push_back(std::move(stage));
    }
    feature_dim = prev;
    p.projection = add_module_at(root, "dpt.embeddings.projection", Conv2d(feature_dim, H, 1, 1, 0, true, a));
  } else {
    p.projection = add_module_at(root, "dpt.embeddings.patch_embeddings.projection",
                                 Conv2d(c.num_channels, H, c.patch_size, c.patch_size, 0, true, a));
  }
  const auto grid = c.image_size / c.patch_size;
  auto& emb = module_at(root, "dpt.embeddings");
  p.cls_token = emb.register_parameter("cls_token", at::empty({1, 1, H}, opts));
  p.position_embeddings = emb.register_parameter("position_embeddings", at::empty({1, grid * grid + 1, H}, opts));
  for (std::int64_t i = 0; i < c.num_hidden_layers; ++i) {
    const std::string base = "dpt.encoder.layer." + std::to_string(i) + ".";
    Parts::Layer L;
    L.q = add_module_at(root, base + "attention.attention.query", Linear(H, H, c.qkv_bias, a));
    L.k = add_module_at(root, base + "attention.attention.key", Linear(H, H, c.qkv_bias, a));
    L.v = add_module_at(root, base + "attention.attention.value", Linear(H, H, c.qkv_bias, a));
    L.out = add_module_at(root, base + "attention.output.dense", Linear(H, H, true, a));
    L.fc1 = add_module_at(root, base + "intermediate.dense", Linear(H, c.intermediate_size, true, a));
    L.fc2 = add_module_at(root, base + "output.dense", Linear(c.intermediate_size, H, true, a));
    L.before = add_module_at(root, base + "layernorm_before", LayerNorm(H, c.layer_norm_eps, a));
    L.after = add_module_at(root, base + "layernorm_after", LayerNorm(H, c.layer_norm_eps, a));
    p.layers.push_back(L);
  }
  p.final_norm = add_module_at(root, "dpt.layernorm", LayerNorm(H, c.layer_norm_eps, a));
  const auto n = c.neck_hidden_sizes.size();
  for (std::size_t i = 0; i < n; ++i) {
    Parts::Reassemble R;
    const std::string base = "neck.reassemble_stage.layers." + std::to_string(i) + ".";
    const auto ch = c.neck_hidden_sizes[i];
    const double f = c.reassemble_factors[i];
    if (c.is_hybrid && i <= 1) {
      R.identity = true;
    } else {
      R.projection = add_module_at(root, base + "projection", Conv2d(H, ch, 1, 1, 0, true, a));
      if (f > 1) R.up = add_module_at(root, base + "resize", ConvTranspose2d(ch, ch, std::llround(f), a));
      if (f < 1) R.down = add_module_at(root, base + "resize", Conv2d(ch, ch, 3, std::llround(1.0 / f), 1, true, a));
      if (c.readout_type == "project")
        R.readout = add_module_at(root, "neck.reassemble_stage.readout_projects." + std::to_string(i) + ".0",
                                  Linear(2 * H, H, true, a));
    }
    p.reassemble.push_back(R);
  }
  const auto F = c.fusion_hidden_size;
  for (std::size_t i = 0; i < n; ++i)
    p.neck_convs.push_back(add_module_at(root, "neck.convs." + std::to_string(i),
                                         Conv2d(c.neck_hidden_sizes[i], F, 3, 1, 1, false, a)));
  const bool bn = c.use_batch_norm_in_fusion_residual;
  for (std::size_t i = 0; i < n; ++i) {
    const std::string base = "neck.fusion_stage.layers." + std::to_string(i) + ".";
    Parts::Fusion L;
    L.projection = add_module_at(root, base + "projection", Conv2d(F, F, 1, 1, 0, true, a));
    for (int r = 1; r <= 2; ++r) {
      auto& R = r == 1 ? L.res1 : L.res2;
      const std::string rb = base + "residual_layer" + std::to_string(r) + ".";
      R.conv1 = add_module_at(root, rb + "convolution1", Conv2d(F, F, 3, 1, 1, !bn, a));
      R.conv2 = add_module_at(root, rb + "convolution2", Conv2d(F, F, 3, 1, 1, !bn, a));
      if (bn) {
        R.bn1 = add_module_at(root, rb + "batch_norm1", BatchNorm2d(F, 1e-5, a));
        R.bn2 = add_module_at(root, rb + "batch_norm2", BatchNorm2d(F, 1e-5, a));
      }
    }
    p.fusion.push_back(L);
  }
  // The head's 32 channels are fixed in transformers too.
  p.head0 = add_module_at(root, "head.head.0", Conv2d(F, F / 2, 3, 1, 1, true, a));
  p.head2 = add_module_at(root, "head.head.2", Conv2d(F / 2, 32, 3, 1, 1, true, a));
  p.head4 = add_module_at(root, "head.head.4", Conv2d(32, 1, 1, 1, 0, true, a));
  if (c.is_hybrid) {
    p.standardized.push_back(&p.stem_conv);
    for (auto& stage : p.stages)
      for (auto& L : stage)
        for (Conv2d* conv : {&L.conv1, &L.conv2, &L.conv3, &L.down})
          if (*conv) p.standardized.push_back(conv);
  }
}

void DPTForDepthEstimationImpl::standardize_weights() {
  torch::NoGradGuard no_grad;
  for (Conv2d* conv : parts_->standardized) {
    auto& w = (*conv)->weight;
    // batch_norm(weight.reshape(1, O, -1), training=True, eps=1e-8): per output channel, biased
    // variance, in float64 so that the once-only rounding is the final one.
    const auto w64 = w.to(at::kDouble).reshape({w.size(0), -1});
    const auto mean = w64.mean(1, true);
    const auto var = (w64 - mean).pow(2).mean(1, true);
    const auto standardized = ((w64 - mean) / at::sqrt(var + 1e-8)).reshape(w.sizes());
    w.copy_(standardized);
  }
}

torch::Tensor DPTForDepthEstimationImpl::forward(const torch::Tensor& pixel_values) {
  const auto& c = config_;
  auto& p = *parts_;
  if (pixel_values.dim() != 4 || pixel_values.size(1) != c.num_channels)
    fail("DPT: pixel_values must be [B, " + std::to_string(c.num_channels) + ", H, W]");
  const auto B = pixel_values.size(0), Hin = pixel_values.size(2), Win = pixel_values.size(3);
  if (Hin % c.patch_size != 0 || Win % c.patch_size != 0)
    fail("DPT: the input size " + std::to_string(Hin) + "x" + std::to_string(Win) + " is not a multiple of " +
         std::to_string(c.patch_size));
  if (c.is_hybrid && (Hin != c.image_size || Win != c.image_size))
    fail("DPT-hybrid: the input must be " + std::to_string(c.image_size) + "x" + std::to_string(c.image_size));
  const auto gh = Hin / c.patch_size, gw = Win / c.patch_size;

  std::vector<torch::Tensor> backbone_maps;  // hybrid: stage1, stage2 outputs
  torch::Tensor tokens;
  if (c.is_hybrid) {
    auto x = c.backbone.same_padding ? pad_same(pixel_values, 7, 2) : pixel_values;
    x = p.stem_conv->forward(x);
    if (!c.backbone.same_padding) x = at::constant_pad_nd(x, {1, 1, 1, 1}, 0.0);
    x = relu_inplace(p.stem_norm->forward(x));
    if (c.backbone.dynamic_pool_pad) x = pad_same(x, 3, 2);
    x = at::max_pool2d(x, {3, 3}, {2, 2});
    for (auto& stage : p.stages) {
      for (auto& L : stage) {
        const auto shortcut = L.down ? L.down_norm->forward(L.down->forward(x)) : x;
        auto h = relu_inplace(L.norm1->forward(L.conv1->forward(x)));
        if (L.stride > 1 && c.backbone.same_padding) h = pad_same(h, 3, L.stride);
        h = relu_inplace(L.norm2->forward(L.conv2->forward(h)));
        h = L.norm3->forward(L.conv3->forward(h));
        x = relu_inplace(h.add_(shortcut));
      }
      backbone_maps.push_back(x);
    }
    tokens = p.projection->forward(backbone_maps.back()).flatten(2).transpose(1, 2);
    backbone_maps.resize(2);
  } else {
    tokens = p.projection->forward(pixel_values).flatten(2).transpose(1, 2);
  }
  // Position embeddings resized (bilinear, align_corners=False) to this grid, as 4.27 does.
  auto pos = p.position_embeddings;
  const auto old_grid = static_cast<std::int64_t>(std::sqrt(double(pos.size(1) - 1)));
  if (old_grid != gh || old_grid != gw) {
    auto grid = pos.narrow(1, 1, pos.size(1) - 1).reshape({1, old_grid, old_grid, -1}).permute({0, 3, 1, 2});
    grid = resize_bilinear(grid, gh, gw, false).permute({0, 2, 3, 1}).reshape({1, gh * gw, -1});
    pos = at::cat({pos.narrow(1, 0, 1), grid}, 1);
  }
  auto x = at::cat({p.cls_token.expand({B, -1, -1}), tokens}, 1) + pos;
  if (capture_) (*capture_)["embeddings"] = x;

  // Encoder: the outputs of the layers named by backbone_out_indices (the hybrid: the last two
  // of them, the first two neck inputs being the BiT maps), before the final layernorm.
  std::vector<std::int64_t> wanted(c.backbone_out_indices.begin() + (c.is_hybrid ? 2 : 0),
                                   c.backbone_out_indices.end());
  std::vector<torch::Tensor> hidden = backbone_maps;
  const auto heads = c.num_attention_heads;
  const double scale = 1.0 / std::sqrt(double(c.hidden_size / heads));
  for (std::int64_t i = 0; i < c.num_hidden_layers; ++i) {
    auto& L = p.layers[i];
    const auto h = L.before->forward(x);
    const auto attn = attention(L.q->forward(h), L.k->forward(h), L.v->forward(h), heads, scale, false);
    x = L.out->forward(attn) + x;
    x = L.fc2->forward(at::gelu(L.fc1->forward(L.after->forward(x)))) + x;
    if (std::find(wanted.begin(), wanted.end(), i) != wanted.end()) hidden.push_back(x);
  }

  // Reassemble: tokens -> maps at 1/4 ... 1/32 of the input (readout token projected in).
  const auto n = c.neck_hidden_sizes.size();
  std::vector<torch::Tensor> features;
  for (std::size_t i = 0; i < n; ++i) {
    auto h = hidden[i];
    const bool ignored = std::find(c.neck_ignore_stages.begin(), c.neck_ignore_stages.end(),
                                   static_cast<std::int64_t>(i)) != c.neck_ignore_stages.end();
    if (!ignored) {
      auto tok = h.narrow(1, 1, h.size(1) - 1);
      const auto cls = h.select(1, 0);
      if (c.readout_type == "project") {
        tok = at::gelu(p.reassemble[i].readout->forward(at::cat({tok, cls.unsqueeze(1).expand_as(tok)}, -1)));
      } else if (c.readout_type == "add") {
        tok = tok + cls.unsqueeze(1);
      }
      h = tok.transpose(1, 2).reshape({B, -1, gh, gw});
      auto& R = p.reassemble[i];
      if (!R.identity) {
        h = R.projection->forward(h);
        if (R.up) h = R.up->forward(h);
        if (R.down) h = R.down->forward(h);
      }
    }
    features.push_back(p.neck_convs[i]->forward(h));
  }

  // Fusion, from the coarsest map up.
  auto residual_unit = [&](Parts::Residual& R, const torch::Tensor& in) {
    auto h = R.conv1->forward(at::relu(in));
    if (R.bn1) h = R.bn1->forward(h);
    h = R.conv2->forward(at::relu(h));
    if (R.bn2) h = R.bn2->forward(h);
    return h + in;
  };
  std::vector<torch::Tensor> fused;
  torch::Tensor f;
  for (std::size_t k = 0; k < n; ++k) {
    auto& L = p.fusion[k];
    auto h = features[n - 1 - k];
    if (k == 0) {
      f = h;
    } else {
      if (h.sizes() != f.sizes()) h = resize_bilinear(h, f.size(2), f.size(3), false);
      f = f + residual_unit(L.res1, h);
    }
    f = residual_unit(L.res2, f);
    f = resize_bilinear(f, f.size(2) * 2, f.size(3) * 2, true);
    f = L.projection->forward(f);
    fused.push_back(f);
  }
  if (capture_) (*capture_)["neck_last"] = fused.back();
  const auto idx = c.head_in_index < 0 ? c.head_in_index + static_cast<std::int64_t>(n) : c.head_in_index;
  auto h = p.head0->forward(fused[idx]);
  h = resize_bilinear(h, h.size(2) * 2, h.size(3) * 2, true);
  h = relu_inplace(p.head2->forward(h));
  h = relu_inplace(p.head4->forward(h));
  return h.squeeze(1);
}

DPTForDepthEstimation load_dpt(const std::string& dir, c10::ScalarType dtype, const c10::Device& device) {
  const std::string config_path = dir + "/config.json";
  const json j = read_component_config(dir);
  require_class_name(j, config_path, "DPTForDepthEstimation");
  const DPTConfig config = DPTConfig::from_json(j, config_path);
  auto file = SafetensorsFile::open(find_weights_file(dir, "model"));
  // float32 first: the BiT weights are standardised before any rounding to bf16.
  DPTForDepthEstimation model(config, LayerAlloc{c10::kFloat});
  load_weights(*model, *file, c10::kFloat);
  model->standardize_weights();
  model->eval();
  if (dtype != c10::kFloat) model->to(dtype);
  if (!device.is_cpu()) model->to(device);
  return model;
}

}  // namespace texture::diffusion
