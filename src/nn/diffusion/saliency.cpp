#include "nn/diffusion/saliency.h"

#include <ATen/ATen.h>
#include <torch/utils.h>

#include "core/error.h"
#include "nn/diffusion/image_tensor.h"
#include "nn/diffusion/photo_networks.h"
#include "nn/diffusion/runtime.h"
#include "nn/diffusion/vision_layers.h"

namespace texture::diffusion {

std::unique_ptr<SaliencyModel::Impl> SaliencyModel::Impl::open(const std::string& dir, const DepthEstimatorOptions& o) {
  auto impl = std::make_unique<Impl>();
  init_torch_runtime();
  impl->device = choose_device(o.device);
  impl->dtype = parse_dtype(o.dtype, impl->device);
  impl->model = load_u2net(dir, impl->dtype, impl->device);
  return impl;
}

std::vector<at::Tensor> SaliencyModel::Impl::outputs(const at::Tensor& input) const {
  torch::NoGradGuard no_grad;
  auto out = model->forward(input.to(device, dtype));
  for (auto& t : out) t = t.to(at::kCPU, at::kFloat);
  return out;
}

SaliencyModel::SaliencyModel(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SaliencyModel::~SaliencyModel() = default;

std::unique_ptr<SaliencyModel> SaliencyModel::load(const std::string& dir, const DepthEstimatorOptions& o) {
  return std::unique_ptr<SaliencyModel>(new SaliencyModel(Impl::open(dir, o)));
}

Image SaliencyModel::predict_mask(const Image& rgb) const {
  auto x = rgb_tensor(rgb);
  const auto H = x.size(2), W = x.size(3);
  const auto S = impl_->input_size;
  // RescaleT(320): skimage's resize (bilinear, antialiased when shrinking).
  if (H != S || W != S) {
    const bool shrink = H > S || W > S;
    x = shrink ? at::_upsample_bilinear2d_aa(x, {S, S}, false) : at::upsample_bilinear2d(x, {S, S}, false);
  }
  const auto d0 = impl_->outputs(u2net_preprocess(x))[0];
  auto mask = norm_pred(d0.select(1, 0)).unsqueeze(1);
  // Back to the photo's size (the reference saves it with PIL's bilinear resize).
  if (H != S || W != S) mask = resize_bilinear(mask, H, W, false).clamp(0, 1);
  return tensor_to_image(mask);
}

}  // namespace texture::diffusion
