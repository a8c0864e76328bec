#include "nn/diffusion/checkpointing.h"

#include <atomic>

#include <ATen/autocast_mode.h>

#include <ATen/core/ivalue.h>
#include <torch/csrc/autograd/autograd.h>
#include <torch/csrc/autograd/custom_function.h>
#include <torch/csrc/autograd/grad_mode.h>

#include "core/error.h"
#include "nn/diffusion/torch_compat.h"

namespace texture::diffusion {
namespace {

std::atomic<std::int64_t> g_recomputations{0};

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// The closure travels in the context as an IValue capsule (saved_data holds IValues only).
struct FnHolder : torch::CustomClassHolder {
  CheckpointedFn fn;
  AutocastState autocast;  // the forward's, re-applied for the recomputation
};

// Sets the thread's autocast state for the recomputation and restores it afterwards.
class AutocastStateGuard {
 public:
  explicit AutocastStateGuard(const AutocastState& during) : saved_(AutocastState::current()) { during.apply(); }
  ~AutocastStateGuard() { saved_.apply(); }
  AutocastStateGuard(const AutocastStateGuard&) = delete;
  AutocastStateGuard& operator=(const AutocastStateGuard&) = delete;

 private:
  AutocastState saved_;
};

class CheckpointFunction : public torch::autograd::Function<CheckpointFunction> {
 public:
  // `inputs` is a TensorList (not a variable_list): Function::apply recognises a list of
  // inputs only as an ArrayRef; a std::vector would count as one non-tensor argument.
  static variable_list forward(AutogradContext* ctx, c10::intrusive_ptr<FnHolder> holder, at::TensorList inputs) {
    std::vector<at::Tensor> plain;
    plain.reserve(inputs.size());
    for (const auto& t : inputs) plain.push_back(t.defined() ? t.detach() : t);
    variable_list outputs;
    {
      at::NoGradGuard no_grad;
      outputs = holder->fn(plain);
    }
    ctx->save_for_backward(variable_list(inputs.begin(), inputs.end()));
    ctx->saved_data["fn"] = c10::IValue::make_capsule(holder);
    return outputs;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const auto capsule = ctx->saved_data["fn"].toCapsule();  // keeps the holder alive
    const auto* holder = static_cast<const FnHolder*>(capsule.get());
    const variable_list saved = ctx->get_saved_variables();
    std::vector<at::Tensor> inputs;
    inputs.reserve(saved.size());
    for (const auto& t : saved) {
      if (!t.defined()) {
        inputs.push_back(t);
        continue;
      }
      auto d = t.detach();
      d.requires_grad_(t.requires_grad());
      inputs.push_back(d);
    }
    variable_list outputs;
    {
      at::AutoGradMode grad(true);
      AutocastStateGuard autocast(holder->autocast);
      // Without the weight cache: the forward's autocast scope has ended and cleared it, so
      // copies cast here would stay in it, and the next forward would read these casts of the
      // weights as they were before the optimizer's step. The recomputed graph keeps the
      // casts it needs.
      const bool cache = at::autocast::is_autocast_cache_enabled();
      at::autocast::set_autocast_cache_enabled(false);
      struct RestoreCache {
        bool on;
        ~RestoreCache() { at::autocast::set_autocast_cache_enabled(on); }
      } restore{cache};
      outputs = holder->fn(inputs);
      g_recomputations.fetch_add(1, std::memory_order_relaxed);
    }
    if (outputs.size() != grad_outputs.size()) fail("checkpointing: the recomputation returned a different output count");
    // Only outputs that are part of the graph take part; a missing gradient is a zero one.
    variable_list roots, grads;
    for (std::size_t i = 0; i < outputs.size(); ++i) {
      if (!outputs[i].defined() || !outputs[i].requires_grad()) continue;
      roots.push_back(outputs[i]);
      grads.push_back(grad_outputs[i].defined() ? grad_outputs[i] : at::zeros_like(outputs[i]));
    }
    if (!roots.empty()) torch::autograd::backward(roots, grads);
    variable_list result;
    result.reserve(inputs.size() + 1);
    result.emplace_back();  // the closure
    for (const auto& t : inputs) result.push_back(t.defined() && t.requires_grad() ? t.grad() : at::Tensor());
    return result;
  }
};

}  // namespace

std::vector<at::Tensor> checkpointed(const CheckpointedFn& fn, const std::vector<at::Tensor>& inputs) {
  if (!at::GradMode::is_enabled()) return fn(inputs);
  auto holder = c10::make_intrusive<FnHolder>();
  holder->fn = fn;
  holder->autocast = AutocastState::current();
  return CheckpointFunction::apply(holder, at::TensorList(inputs));
}

std::int64_t checkpoint_recomputation_count() { return g_recomputations.load(std::memory_order_relaxed); }

}  // namespace texture::diffusion
