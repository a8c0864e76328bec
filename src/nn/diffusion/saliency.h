// Salient-object masks for photos (METHOD.md s5, "From images"): U^2-Net (U2NET or U2NETP,
// xuebinqin/U-2-Net model/u2net.py) with the reference test script's preprocessing and normPRED.
// No libtorch in this header: the photo data set (transfer/) codes against it.
#pragma once

#include <memory>
#include <string>

#include "nn/diffusion/depth_estimator.h"  // DepthEstimatorOptions (dtype, device)
#include "image/image.h"

namespace texture::diffusion {

class SaliencyModel {
 public:
  // DIR: a folder with model.safetensors (U^2-Net state-dict names: stage1.* ... outconv.*), or
  // the .safetensors file itself. Error (one line) for anything else.
  static std::unique_ptr<SaliencyModel> load(const std::string& dir, const DepthEstimatorOptions& options);
  ~SaliencyModel();

  // H x W x 1 in [0, 1] at the input size: normPRED of d0, the input resized to the model's
  // size (320 for U^2-Net) and the mask resized back.
  Image predict_mask(const Image& rgb) const;

  struct Impl;

 private:
  explicit SaliencyModel(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace texture::diffusion
