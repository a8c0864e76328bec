#include "diffusion/saliency.h"

#include "core/error.h"

namespace texture::diffusion {

struct SaliencyModel::Impl {};

SaliencyModel::SaliencyModel(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SaliencyModel::~SaliencyModel() = default;

std::unique_ptr<SaliencyModel> SaliencyModel::load(const std::string&, const DepthEstimatorOptions&) {
  throw Error("saliency model: not implemented yet");
}
Image SaliencyModel::predict_mask(const Image&) const { throw Error("saliency model: not implemented yet"); }

}  // namespace texture::diffusion
