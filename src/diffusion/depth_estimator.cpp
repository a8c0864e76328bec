#include "diffusion/depth_estimator.h"

#include "core/error.h"

namespace texture::diffusion {

struct DepthEstimator::Impl {};

DepthEstimator::DepthEstimator(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
DepthEstimator::~DepthEstimator() = default;

std::unique_ptr<DepthEstimator> DepthEstimator::load(const std::string&, const DepthEstimatorOptions&) {
  throw Error("depth estimator: not implemented yet");
}
Image DepthEstimator::predict_depth(const Image&) const { throw Error("depth estimator: not implemented yet"); }
Image DepthEstimator::depth_map(const Image&, int) const { throw Error("depth estimator: not implemented yet"); }

}  // namespace texture::diffusion
