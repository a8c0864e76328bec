// U^2-Net salient object detection (Qin et al. 2020; xuebinqin/U-2-Net model/u2net.py): U2NET
// and the small U2NETP, the same eleven RSU stages (RSU-7 ... RSU-4F) with other channel
// counts, which are read from the weight shapes. Submodule names mirror the reference
// state_dict ("stage1.rebnconvin.conv_s1.weight", ..., "side1.*", "outconv.*").
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include "nn/diffusion/layers.h"
#include "io/safetensors.h"

namespace texture::diffusion {

struct RSUChannels {
  std::int64_t in = 0, mid = 0, out = 0;
};

struct U2NetConfig {
  // stage1 ... stage6, stage5d, stage4d, stage3d, stage2d, stage1d (kU2NetStages order).
  std::array<RSUChannels, 11> stages;
  std::int64_t out_channels = 1;

  static U2NetConfig u2net();   // U2NET(3, 1): 44.0 M parameters
  static U2NetConfig u2netp();  // U2NETP(3, 1): 1.13 M parameters
  // From a checkpoint's shapes; Error naming the file when a tensor is missing.
  static U2NetConfig from_weights(const SafetensorsFile& f);
};

// The stage names, and each stage's RSU depth (4 with `dilated` true is RSU-4F).
struct U2NetStage {
  const char* name;
  int depth;
  bool dilated;
};
extern const std::array<U2NetStage, 11> kU2NetStages;

class U2NetImpl : public torch::nn::Module {
 public:
  explicit U2NetImpl(const U2NetConfig& c, LayerAlloc alloc = {});
  // x [B, 3, H, W] (normalised, any size) -> d0 ... d6, each [B, out, H, W] after the sigmoid
  // (d0 is the fused map).
  std::vector<torch::Tensor> forward(const torch::Tensor& x);

  struct Parts;

 private:
  std::shared_ptr<Parts> parts_;
};
TORCH_MODULE(U2Net);

// The reference test script's preprocessing of RGB in [0, 1] ([B, 3, H, W], any float):
// divided by its maximum, then ImageNet mean / std. Returned in float32.
torch::Tensor u2net_preprocess(const torch::Tensor& rgb);
// normPRED: (p - min) / (max - min) per image, of a [B, H, W] map.
torch::Tensor norm_pred(const torch::Tensor& p);

// A U^2-Net checkpoint: DIR/model.safetensors (or a .safetensors file given directly), in dtype.
U2Net load_u2net(const std::string& dir_or_file, c10::ScalarType dtype, const c10::Device& device);

}  // namespace texture::diffusion
