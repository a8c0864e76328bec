// The tensor-level halves of DepthEstimator and SaliencyModel (depth_estimator.h, saliency.h):
// preprocessing, network and post-processing as separate steps, so that the fixture tests and
// `texture debug run depth-estimator | saliency` run exactly the code the classes run, from the
// fixture's own network inputs.
#pragma once

#include <string>
#include <vector>

#include <ATen/Tensor.h>
#include <nlohmann/json.hpp>

#include "nn/diffusion/depth_estimator.h"
#include "nn/diffusion/dpt.h"
#include "nn/diffusion/saliency.h"
#include "nn/diffusion/u2net.h"

namespace texture::diffusion {

// transformers' DPTImageProcessor settings (preprocessor_config.json).
struct DPTPreprocessor {
  bool do_resize = true;
  std::int64_t height = 384, width = 384;
  bool keep_aspect_ratio = false;
  std::int64_t ensure_multiple_of = 1;
  double scale = 1.0;  // applied to RGB in [0, 1]: 255 * rescale_factor (1 when do_rescale)
  bool do_normalize = true;
  std::vector<double> mean{0.5, 0.5, 0.5}, std{0.5, 0.5, 0.5};

  // `j` null: the defaults at `image_size`.
  static DPTPreprocessor from_json(const nlohmann::json& j, const std::string& path, std::int64_t image_size);
  // The resized size for an input of h x w (multiples of `multiple`, the patch size).
  std::pair<std::int64_t, std::int64_t> output_size(std::int64_t h, std::int64_t w, std::int64_t multiple) const;
  // rgb [B, 3, H, W] in [0, 1] -> pixel_values (bicubic resize, antialiased when shrinking).
  at::Tensor operator()(const at::Tensor& rgb, std::int64_t multiple, bool fixed_size) const;
};

// diffusers' StableDiffusionDepth2ImgPipeline.prepare_depth_map after the estimator:
// predicted_depth [B, H, W] -> bicubic (align_corners=False) to h x w -> per sample
// 2 (d - min) / (max - min) - 1, [B, 1, h, w] float32. A constant map gives zeros.
at::Tensor depth2img_depth_map(const at::Tensor& predicted_depth, std::int64_t h, std::int64_t w);

struct DepthEstimator::Impl {
  mutable DPTForDepthEstimation model{nullptr};
  DPTPreprocessor preprocessor;
  c10::ScalarType dtype = c10::kFloat;
  c10::Device device = c10::kCPU;
  std::string root;  // the folder the model came from

  static std::unique_ptr<Impl> open(const std::string& dir_or_repo, const DepthEstimatorOptions& o);
  at::Tensor pixel_values(const at::Tensor& rgb) const;       // [B, 3, H, W] in [0, 1]
  at::Tensor predicted_depth(const at::Tensor& pixel_values) const;  // float32 [B, H, W]
};

struct SaliencyModel::Impl {
  mutable U2Net model{nullptr};
  std::int64_t input_size = 320;  // RescaleT(320) of the reference test script
  c10::ScalarType dtype = c10::kFloat;
  c10::Device device = c10::kCPU;

  static std::unique_ptr<Impl> open(const std::string& dir, const DepthEstimatorOptions& o);
  // input [B, 3, H, W] (u2net_preprocess output) -> d0 ... d6 in float32.
  std::vector<at::Tensor> outputs(const at::Tensor& input) const;
};

// An Image (RGB, RGBA or grey) as [1, 3, H, W] float32 RGB.
at::Tensor rgb_tensor(const Image& image);

}  // namespace texture::diffusion
