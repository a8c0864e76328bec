#include "nn/diffusion/module_tree.h"

namespace texture::diffusion {

torch::nn::Module& module_at(torch::nn::Module& root, const std::string& path) {
  torch::nn::Module* m = &root;
  std::size_t start = 0;
  while (start <= path.size()) {
    const auto dot = path.find('.', start);
    const std::string part = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    auto children = m->named_children();
    if (const auto* found = children.find(part)) {
      m = found->get();
    } else {
      auto child = std::make_shared<torch::nn::Module>();
      m->register_module(part, child);
      m = child.get();
    }
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return *m;
}

}  // namespace texture::diffusion
