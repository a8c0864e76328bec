// Loading (and, for make-tiny-model, saving) the weights of a torch::nn::Module from/to a
// safetensors file with diffusers / transformers state_dict names, plus the small helpers every
// network loader shares: reading a component's config.json, finding its weights file, and
// moving tensors between safetensors views and torch.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>
#include <torch/nn/module.h>

#include "io/safetensors.h"

namespace texture::diffusion {

// Copies every parameter and buffer of `m` from `f`, converting F16/BF16/F32/F64 to `dtype`
// (and to the module's device). The match is exact: a tensor of the module missing from the
// file, a tensor of the file the module does not have, or a shape mismatch is an Error naming
// the file and the tensor. Tensors named `*position_ids` (a non-persistent buffer old
// transformers checkpoints still carry) are ignored. `rename`, if given, maps a file name to
// the module's name (e.g. old VAE attention names); return "" to drop a tensor on purpose.
void load_weights(torch::nn::Module& m, const SafetensorsFile& f, c10::ScalarType dtype,
                  const std::function<std::string(const std::string&)>& rename = {});

// Writes the module's parameters and buffers with their state_dict names, stored as `dtype`
// (F32, F16 or BF16), atomically, with __metadata__ format=pt like diffusers.
void save_weights(const torch::nn::Module& m, const std::string& path, DType dtype = DType::F32);

// The weights file of a component folder: STEM.safetensors, else STEM.fp16.safetensors
// (stem "diffusion_pytorch_model" or "model"). Error naming the folder when neither exists
// (and a hint when only a .bin / .ckpt pickle is there, which we do not read).
std::string find_weights_file(const std::string& component_dir, const std::string& stem);

// DIR/config.json parsed; Error "DIR/config.json: ..." when missing or not a JSON object.
nlohmann::json read_component_config(const std::string& component_dir);

// Checks `_class_name` (diffusers) or `architectures[0]` / `model_type` (transformers) against
// `expected`; Error "PATH: is a X, expected Y" otherwise. A config without either key passes.
void require_class_name(const nlohmann::json& config, const std::string& config_path,
                        const std::string& expected);

struct ModelSize {
  std::int64_t parameters = 0;  // number of scalars in parameters and buffers
  std::int64_t bytes = 0;       // their storage in the current dtype
};
ModelSize model_size(const torch::nn::Module& m);
std::string describe_model_size(const ModelSize& s);  // "865.9 M parameters, 1.73 GB"

// A copy of a safetensors view as a torch tensor on the CPU: floating dtypes become `float_dtype`
// (default float32), integer dtypes int64.
torch::Tensor tensor_from_view(const TensorView& v, c10::ScalarType float_dtype = c10::kFloat);
// Adds a tensor to a writer: floating tensors as F32, integer tensors as I64 (any device/dtype).
void add_tensor(SafetensorsWriter& w, const std::string& name, const torch::Tensor& t);

}  // namespace texture::diffusion
