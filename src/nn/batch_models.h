// The models of a `texture batch run` process: loaded once and kept for every item whose runs
// need the same ones (models, concept, dtype, inpainting), reconfigured per item
// (DiffusionViewGenerator::use_config). An item that needs others replaces them.
#pragma once

#include <memory>
#include <string>

#include "nn/diffusion_generator.h"

namespace texture {

class BatchModels {
 public:
  DiffusionViewGenerator& generator_for(const MethodConfig& config, const DiffusionModelPaths& paths);
  int loads() const { return loads_; }  // how often models were loaded

 private:
  std::string key_;
  std::unique_ptr<DiffusionViewGenerator> generator_;
  int loads_ = 0;
};

}  // namespace texture
