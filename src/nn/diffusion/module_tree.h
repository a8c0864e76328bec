// Building a torch::nn::Module tree whose state_dict names follow a reference implementation
// (transformers' "dpt.encoder.layer.3.attention.output.dense") without one C++ class per
// Python class: empty container modules stand in for the levels that hold no tensors.
#pragma once

#include <memory>
#include <string>

#include <torch/nn/module.h>

namespace texture::diffusion {

// The module at the dotted `path` below `root`, creating empty containers where missing.
torch::nn::Module& module_at(torch::nn::Module& root, const std::string& path);

// Registers `layer` (a TORCH_MODULE holder) as the dotted `path` below `root`; returns it.
template <class Holder>
Holder add_module_at(torch::nn::Module& root, const std::string& path, Holder layer) {
  const auto dot = path.rfind('.');
  torch::nn::Module& parent = dot == std::string::npos ? root : module_at(root, path.substr(0, dot));
  parent.register_module(dot == std::string::npos ? path : path.substr(dot + 1), layer);
  return layer;
}

}  // namespace texture::diffusion
