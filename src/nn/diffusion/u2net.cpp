#include "nn/diffusion/u2net.h"

#include <filesystem>

#include <ATen/ATen.h>
#include <torch/utils.h>

#include "core/error.h"
#include "nn/diffusion/module_tree.h"
#include "nn/diffusion/vision_layers.h"
#include "nn/diffusion/weights.h"

namespace texture::diffusion {
namespace fs = std::filesystem;
namespace {
// In place: the argument is always a fresh temporary.
torch::Tensor relu_inplace(torch::Tensor x) { return x.relu_(); }
}  // namespace

const std::array<U2NetStage, 11> kU2NetStages = {{{"stage1", 7, false},
                                                  {"stage2", 6, false},
                                                  {"stage3", 5, false},
                                                  {"stage4", 4, false},
                                                  {"stage5", 4, true},
                                                  {"stage6", 4, true},
                                                  {"stage5d", 4, true},
                                                  {"stage4d", 4, false},
                                                  {"stage3d", 5, false},
                                                  {"stage2d", 6, false},
                                                  {"stage1d", 7, false}}};

U2NetConfig U2NetConfig::u2net() {
  U2NetConfig c;
  c.stages = {{{3, 32, 64},
               {64, 32, 128},
               {128, 64, 256},
               {256, 128, 512},
               {512, 256, 512},
               {512, 256, 512},
               {1024, 256, 512},
               {1024, 128, 256},
               {512, 64, 128},
               {256, 32, 64},
               {128, 16, 64}}};
  return c;
}

U2NetConfig U2NetConfig::u2netp() {
  U2NetConfig c;
  c.stages = {{{3, 16, 64},
               {64, 16, 64},
               {64, 16, 64},
               {64, 16, 64},
               {64, 16, 64},
               {64, 16, 64},
               {128, 16, 64},
               {128, 16, 64},
               {128, 16, 64},
               {128, 16, 64},
               {128, 16, 64}}};
  return c;
}

U2NetConfig U2NetConfig::from_weights(const SafetensorsFile& f) {
  auto shape = [&](const std::string& name) {
    const auto* v = f.find(name);
    if (!v) fail_file(f.path(), "has no tensor " + name + " (not a U^2-Net checkpoint with model/u2net.py names)");
    if (v->shape.size() != 4) fail_file(f.path(), name + " is not a convolution weight");
    return v->shape;
  };
  U2NetConfig c;
  for (std::size_t s = 0; s < kU2NetStages.size(); ++s) {
    const std::string base = std::string(kU2NetStages[s].name) + ".";
    const auto in = shape(base + "rebnconvin.conv_s1.weight");
    const auto first = shape(base + "rebnconv1.conv_s1.weight");
    c.stages[s] = {in[1], first[0], in[0]};
  }
  c.out_channels = shape("outconv.weight")[0];
  return c;
}

struct U2NetImpl::Parts {
  struct Rebn {
    mutable DilatedConv2d conv{nullptr};
    mutable BatchNorm2d bn{nullptr};
    torch::Tensor operator()(const torch::Tensor& x) const { return relu_inplace(bn->forward(conv->forward(x))); }
  };
  struct RSU {
    int depth = 0;
    bool dilated = false;
    Rebn in;
    std::vector<Rebn> enc;  // rebnconv1 ... rebnconvL
    std::vector<Rebn> dec;  // rebnconv(L-1)d ... rebnconv1d
  };
  std::vector<RSU> stages;
  std::vector<Conv2d> sides;  // side1 ... side6
  Conv2d outconv{nullptr};
};

namespace {

torch::Tensor pool(const torch::Tensor& x) {
  return at::max_pool2d(x, {2, 2}, {2, 2}, {0, 0}, {1, 1}, /*ceil_mode=*/true);
}
// _upsample_like: F.upsample(src, size=tar.shape[2:], mode="bilinear") (align_corners False).
torch::Tensor upsample_like(const torch::Tensor& src, const torch::Tensor& tar) {
  return resize_bilinear(src, tar.size(2), tar.size(3), false);
}

torch::Tensor run_rsu(const U2NetImpl::Parts::RSU& r, const torch::Tensor& x) {
  const auto hxin = r.in(x);
  const int L = r.depth;
  std::vector<torch::Tensor> enc;  // hx1 ... hxL
  if (r.dilated) {
    // RSU-4F: no pooling, dilations 1, 2, 4, 8 then back down.
    auto h = hxin;
    for (int i = 0; i < L; ++i) {
      h = r.enc[i](h);
      enc.push_back(h);
    }
  } else {
    auto h = hxin;
    for (int i = 0; i < L; ++i) {
      if (i > 0 && i < L - 1) h = pool(h);  // pools after rebnconv1 ... rebnconv(L-2)
      h = r.enc[i](h);
      enc.push_back(h);
    }
  }
  auto d = r.dec[0](at::cat({enc[L - 1], enc[L - 2]}, 1));
  for (int k = 1; k < L - 1; ++k) {
    const auto& skip = enc[L - 2 - k];
    if (!r.dilated) d = upsample_like(d, skip);
    d = r.dec[k](at::cat({d, skip}, 1));
  }
  return d + hxin;
}

}  // namespace

U2NetImpl::U2NetImpl(const U2NetConfig& c, LayerAlloc a) : parts_(std::make_shared<Parts>()) {
  auto& root = *this;
  auto rebn = [&](const std::string& path, std::int64_t in, std::int64_t out, std::int64_t dilation) {
    Parts::Rebn r;
    r.conv = add_module_at(root, path + ".conv_s1", DilatedConv2d(in, out, 3, dilation, a));
    r.bn = add_module_at(root, path + ".bn_s1", BatchNorm2d(out, 1e-5, a));
    return r;
  };
  for (std::size_t s = 0; s < kU2NetStages.size(); ++s) {
    const auto& st = kU2NetStages[s];
    const auto ch = c.stages[s];
    const std::string base = st.name;
    Parts::RSU r;
    r.depth = st.depth;
    r.dilated = st.dilated;
    r.in = rebn(base + ".rebnconvin", ch.in, ch.out, 1);
    for (int i = 1; i <= st.depth; ++i) {
      const std::int64_t dil = st.dilated ? (1 << (i - 1)) : (i == st.depth ? 2 : 1);
      r.enc.push_back(rebn(base + ".rebnconv" + std::to_string(i), i == 1 ? ch.out : ch.mid, ch.mid, dil));
    }
    for (int i = st.depth - 1; i >= 1; --i) {
      const std::int64_t dil = st.dilated ? (1 << (i - 1)) : 1;
      r.dec.push_back(rebn(base + ".rebnconv" + std::to_string(i) + "d", 2 * ch.mid, i == 1 ? ch.out : ch.mid, dil));
    }
    parts_->stages.push_back(std::move(r));
  }
  // side1 ... side5 read the decoder stages stage1d ... stage5d, side6 reads stage6.
  const std::array<std::size_t, 6> side_from = {10, 9, 8, 7, 6, 5};
  for (int i = 0; i < 6; ++i)
    parts_->sides.push_back(add_module_at(root, "side" + std::to_string(i + 1),
                                          Conv2d(c.stages[side_from[i]].out, c.out_channels, 3, 1, 1, true, a)));
  parts_->outconv = add_module_at(root, "outconv", Conv2d(6 * c.out_channels, c.out_channels, 1, 1, 0, true, a));
}

std::vector<torch::Tensor> U2NetImpl::forward(const torch::Tensor& x) {
  auto& p = *parts_;
  auto& S = p.stages;
  // Encoder stage1 ... stage6 with a pool between each.
  std::vector<torch::Tensor> enc;
  auto h = x;
  for (int s = 0; s < 6; ++s) {
    if (s > 0) h = pool(h);
    h = run_rsu(S[s], h);
    enc.push_back(h);
  }
  // Decoder stage5d ... stage1d; dec[k] pairs with enc[4 - k].
  std::vector<torch::Tensor> dec;
  auto d = enc[5];
  for (int k = 0; k < 5; ++k) {
    const auto& skip = enc[4 - k];
    d = run_rsu(S[6 + k], at::cat({upsample_like(d, skip), skip}, 1));
    dec.push_back(d);
  }
  // Side outputs from hx1d, hx2d, ..., hx5d, hx6, all at hx1d's size.
  const std::array<torch::Tensor, 6> side_in = {dec[4], dec[3], dec[2], dec[1], dec[0], enc[5]};
  std::vector<torch::Tensor> sides;
  for (int i = 0; i < 6; ++i) {
    auto s = p.sides[i]->forward(side_in[i]);
    if (i > 0) s = upsample_like(s, sides[0]);
    sides.push_back(s);
  }
  const auto d0 = p.outconv->forward(at::cat(sides, 1));
  std::vector<torch::Tensor> out{at::sigmoid(d0)};
  for (const auto& s : sides) out.push_back(at::sigmoid(s));
  return out;
}

torch::Tensor u2net_preprocess(const torch::Tensor& rgb) {
  auto x = rgb.to(at::kFloat);
  const auto B = x.size(0);
  const auto max = x.reshape({B, -1}).amax(1).clamp_min(1e-12).view({B, 1, 1, 1});
  x = x / max;
  const auto mean = at::tensor({0.485f, 0.456f, 0.406f}, x.options()).view({1, 3, 1, 1});
  const auto std = at::tensor({0.229f, 0.224f, 0.225f}, x.options()).view({1, 3, 1, 1});
  return (x - mean) / std;
}

torch::Tensor norm_pred(const torch::Tensor& p) {
  const auto B = p.size(0);
  const auto flat = p.reshape({B, -1});
  const auto mn = flat.amin(1).view({B, 1, 1});
  const auto mx = flat.amax(1).view({B, 1, 1});
  return (p - mn) / (mx - mn).clamp_min(1e-12);
}

U2Net load_u2net(const std::string& dir_or_file, c10::ScalarType dtype, const c10::Device& device) {
  std::string path = dir_or_file;
  if (fs::is_directory(path)) {
    path = find_weights_file(dir_or_file, "model");
  } else if (!fs::exists(path)) {
    fail_file(dir_or_file, "does not exist (expected a U^2-Net folder with model.safetensors)");
  } else if (fs::path(path).extension() != ".safetensors") {
    fail_file(dir_or_file, "is not a .safetensors file (convert a U^2-Net .pth as docs/MODELS.md shows)");
  }
  auto file = SafetensorsFile::open(path);
  const auto config = U2NetConfig::from_weights(*file);
  U2Net model(config, LayerAlloc{dtype});
  load_weights(*model, *file, dtype);
  model->eval();
  if (!device.is_cpu()) model->to(device);
  return model;
}

}  // namespace texture::diffusion
