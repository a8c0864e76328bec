// Gradient checkpointing for training (nn/training/trainer.h): a piece of a network runs without
// keeping its activations, and is run again, with grad, when the backward pass reaches it.
// PyTorch has torch.utils.checkpoint; libtorch's C++ API has no counterpart, so this is the
// same "reentrant" scheme written as a torch::autograd::Function: forward under no-grad,
// backward recomputes the piece from its saved inputs and back-propagates through the
// recomputation (parameter gradients accumulate as usual inside that inner backward).
// The piece must be deterministic (no dropout: none of our networks has any); the autocast
// state of the forward is restored for the recomputation, as torch.utils.checkpoint does.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include <ATen/Tensor.h>

namespace texture::diffusion {

using CheckpointedFn = std::function<std::vector<at::Tensor>(const std::vector<at::Tensor>&)>;

// fn(inputs) with its intermediate activations freed. Outputs are the same values as fn's;
// the gradient w.r.t. inputs and the parameters fn uses equals plain autograd's. Without grad
// mode (inference) it simply calls fn. Inputs may be undefined or not require grad.
std::vector<at::Tensor> checkpointed(const CheckpointedFn& fn, const std::vector<at::Tensor>& inputs);

// How many recomputations the backward passes of this process have run (all threads): the
// observable difference between checkpointing and plain autograd, for tests and the bench.
std::int64_t checkpoint_recomputation_count();

}  // namespace texture::diffusion
