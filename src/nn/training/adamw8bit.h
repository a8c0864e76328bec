// AdamW with 8-bit block-wise moments (training/blockwise8.h; Dettmers et al. 2022, what
// diffusers' DreamBooth script runs with --use_8bit_adam): the trainer's optimizer at full size
// (transfer.optimizer). Two bytes of state per parameter element instead of AdamW's eight: for
// the 866 M-parameter depth UNet 1.7 GB instead of 6.9 GB. The update itself is
// torch.optim.AdamW's, computed in float32 from the dequantized moments; what changes
// numerically is only that the moments are stored rounded to the code map between steps.
// Parameters with fewer than min_8bit_size elements (biases, norms) keep float32 moments, as
// bitsandbytes does. CPU only (a fused loop over the float32 parameter and gradient).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <ATen/Tensor.h>

namespace texture::training {

struct BlockwiseAdamWOptions {
  double lr = 1e-3, beta1 = 0.9, beta2 = 0.999, eps = 1e-8, weight_decay = 1e-2;
  std::int64_t min_8bit_size = 4096;  // bitsandbytes' default
};

class BlockwiseAdamW {
 public:
  // params: float32, contiguous, on the CPU (checked; an Error names the parameter's index).
  BlockwiseAdamW(std::vector<at::Tensor> params, const BlockwiseAdamWOptions& options);

  // One update of every parameter that has a gradient (as torch.optim.AdamW: a parameter
  // without one is skipped and its step count does not advance), with the gradients multiplied
  // by grad_scale (gradient clipping). Gradients are float32 or bfloat16 (the trainer's
  // bf16 gradient storage, nn/training/trainer.h).
  void step(float grad_scale = 1.0f);

  // The state (per parameter: step count, moments as codes + absmax or float32) as one
  // safetensors file, written in place from the state's memory (no copy), atomically.
  void save(const std::string& path) const;
  // Reads a file save() wrote for the same parameters (count, sizes and the 8-bit choice are
  // checked; an Error names the file).
  void load(const std::string& path);

  std::int64_t state_bytes() const;  // the moments and absmax, for the bench and the tests
  bool is_8bit(std::size_t param_index) const { return states_.at(param_index).quantized; }

 private:
  struct State {
    std::int64_t step = 0;
    bool quantized = false;
    at::Tensor m, v;                // float32 [n] or uint8 codes [n]
    at::Tensor m_absmax, v_absmax;  // float32 [blocks] when quantized
  };
  std::vector<at::Tensor> params_;
  std::vector<State> states_;
  BlockwiseAdamWOptions options_;
};

}  // namespace texture::training
