// Random-weight depth estimators and saliency networks in the real layouts (make-tiny-model
// --kind dpt-hybrid | dpt | u2netp | u2net, and the benchmarks): tests of the photo workflow
// need complete model folders without a download, and the benchmarks need the real sizes.
// "tiny": the sizes of the depth_saliency fixtures (64 px DPTs); "full": the published
// configurations of stabilityai/stable-diffusion-2-depth's depth_estimator/ (DPT-hybrid,
// Intel/dpt-hybrid-midas) and Intel/dpt-large, and U2NET / U2NETP as the reference builds them.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "nn/diffusion/dpt.h"
#include "nn/diffusion/u2net.h"

namespace texture::diffusion {

enum class VisionModelKind { DPTHybrid, DPT, U2NetP, U2Net };
bool is_vision_model_kind(const std::string& name);
VisionModelKind parse_vision_model_kind(const std::string& name);  // dpt-hybrid | dpt | u2netp | u2net

nlohmann::json random_dpt_config(bool hybrid, bool full_size);  // a transformers config.json
nlohmann::json dpt_preprocessor_config(std::int64_t size);      // SD2-depth's feature_extractor

DPTForDepthEstimation random_dpt(const DPTConfig& c, c10::ScalarType dtype, std::uint64_t seed);
U2Net random_u2net(const U2NetConfig& c, c10::ScalarType dtype, std::uint64_t seed);

// DPT: OUT/{config.json, model.safetensors, preprocessor_config.json}; U^2-Net:
// OUT/model.safetensors. Tiny models in float32, full size in float16. Files written atomically.
void make_random_vision_model(const std::string& out_dir, VisionModelKind kind, bool full_size, std::uint64_t seed);

}  // namespace texture::diffusion
