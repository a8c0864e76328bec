// Monocular depth for photos (METHOD.md s5, "From images"): transformers' DPTForDepthEstimation
// (the DPT-hybrid that stabilityai/stable-diffusion-2-depth ships in depth_estimator/, or the
// plain-ViT DPT of Intel/dpt-large) with the feature extractor's preprocessing, and diffusers'
// depth2img post-processing of its output into the UNet's depth conditioning.
// No libtorch in this header: the photo data set (transfer/) codes against it.
#pragma once

#include <memory>
#include <string>

#include "image/image.h"

namespace texture::diffusion {

struct DepthEstimatorOptions {
  std::string dtype = "fp32";  // fp32 | bf16 | auto (runtime.h parse_dtype)
  std::string device = "auto";
};

class DepthEstimator {
 public:
  // DIR_OR_REPO: a DPTForDepthEstimation folder (config.json + model.safetensors, optional
  // preprocessor_config.json) or an SD2-depth pipeline folder / HF repo id (its depth_estimator/
  // and feature_extractor/). Error (one line) for a folder of the wrong kind.
  static std::unique_ptr<DepthEstimator> load(const std::string& dir_or_repo,
                                              const DepthEstimatorOptions& options);
  ~DepthEstimator();  // pimpl

  // RGB in [0, 1] (extra channels ignored), any size -> predicted_depth, H' x W' x 1 at the
  // network's input size (relative inverse depth: larger is nearer).
  Image predict_depth(const Image& rgb) const;
  // depth2img conditioning: latent_size x latent_size x 1 in [-1, 1] (bicubic resize of the
  // predicted depth, then per-image min-max).
  Image depth_map(const Image& rgb, int latent_size) const;

  struct Impl;

 private:
  explicit DepthEstimator(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace texture::diffusion
