// `texture debug run depth-estimator | saliency --model DIR --case CASE -o OUT`: the
// depth_saliency fixture cases through DepthEstimator / SaliencyModel's own steps, every
// expected output written under the fixture's name (F32). Here so the CLI needs no libtorch.
#pragma once

#include <string>

#include "nn/tools/debug_runners.h"  // RunnerDevice

namespace texture::diffusion {

// Case inputs: pixel_values, depth_map_size. Outputs: predicted_depth, depth_map and the
// intermediate.* tensors the case lists (embeddings, neck_last).
void run_depth_estimator_case(const std::string& model, const std::string& case_path, const std::string& out_path,
                              const RunnerDevice& rd);
// Case input: image. Outputs: input, d0 ... d6, mask.
void run_saliency_case(const std::string& model, const std::string& case_path, const std::string& out_path,
                       const RunnerDevice& rd);

}  // namespace texture::diffusion
