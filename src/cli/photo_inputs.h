// What `texture learn --images` and `texture dataset --images` share: the
// photos with their masks (saliency network loaded only when a photo needs it)
// and the depth estimator, as the callbacks the torch-free photo data set
// (transfer/photo_dataset.h) takes. Needs libtorch (the networks).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "cli/photo_args.h"
#include "core/method_config.h"
#include "transfer/photo_dataset.h"

namespace texture::cli {

// The usable photos: warnings (skipped photos, ignored files) go to stderr as
// "warning: ...". The saliency model (if given) runs only on photos with
// neither a mask file nor alpha; without one, such a photo is an error naming
// the options.
std::vector<Photo> load_photo_set(const PhotoArgs& args, const MethodConfig& config);

// The depth conditioning from `estimator` (a DPTForDepthEstimation folder, or a
// depth model folder / repo id whose depth_estimator/ is used). The returned
// function owns the network.
DepthFunction load_depth_function(const std::string& estimator, const PhotoArgs& args);

}  // namespace texture::cli
