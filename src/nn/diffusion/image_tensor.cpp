#include "nn/diffusion/image_tensor.h"

#include <cstdint>
#include <cstring>

#include <ATen/ATen.h>

namespace texture::diffusion {

at::Tensor image_to_tensor(const Image& image) {
  return at::from_blob(const_cast<float*>(image.data.data()), {image.height, image.width, image.channels}, at::kFloat)
      .permute({2, 0, 1})
      .unsqueeze(0)
      .contiguous();
}

at::Tensor mask_to_tensor(const Mask& mask) {
  return at::from_blob(const_cast<std::uint8_t*>(mask.data.data()), {1, 1, mask.height, mask.width}, at::kByte)
      .to(at::kFloat);
}

Image tensor_to_image(const at::Tensor& t) {
  const at::Tensor hwc = t.detach().to(at::kFloat).squeeze(0).permute({1, 2, 0}).contiguous();
  Image out(static_cast<int>(hwc.size(1)), static_cast<int>(hwc.size(0)), static_cast<int>(hwc.size(2)));
  std::memcpy(out.data.data(), hwc.data_ptr<float>(), out.data.size() * sizeof(float));
  return out;
}

}  // namespace texture::diffusion
