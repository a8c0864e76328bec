#include "diffusion/checkpointing.h"

#include <ATen/autocast_mode.h>
#include <ATen/core/ivalue.h>
#include <torch/csrc/autograd/autograd.h>
#include <torch/csrc/autograd/custom_function.h>
#include <torch/csrc/autograd/grad_mode.h>

#include "core/error.h"

namespace texture::diffusion {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// The closure travels in the context as an IValue capsule (saved_data holds IValues only).
struct FnHolder : torch::CustomClassHolder {
  CheckpointedFn fn;
  bool cpu_autocast = false, gpu_autocast = false;
  at::ScalarType cpu_dtype = at::kBFloat16, gpu_dtype = at::kHalf;
};

// Sets the thread's autocast state for the recomputation and restores it afterwards.
class AutocastState {
 public:
  explicit AutocastState(const FnHolder& h)
      : cpu_(at::autocast::is_cpu_enabled()),
        gpu_(at::autocast::is_enabled()),
        cpu_dtype_(at::autocast::get_autocast_cpu_dtype()),
        gpu_dtype_(at::autocast::get_autocast_gpu_dtype()) {
    at::autocast::set_cpu_enabled(h.cpu_autocast);
    at::autocast::set_enabled(h.gpu_autocast);
    at::autocast::set_autocast_cpu_dtype(h.cpu_dtype);
    at::autocast::set_autocast_gpu_dtype(h.gpu_dtype);
  }
  ~AutocastState() {
    at::autocast::set_cpu_enabled(cpu_);
    at::autocast::set_enabled(gpu_);
    at::autocast::set_autocast_cpu_dtype(cpu_dtype_);
    at::autocast::set_autocast_gpu_dtype(gpu_dtype_);
  }

 private:
  bool cpu_, gpu_;
  at::ScalarType cpu_dtype_, gpu_dtype_;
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
      AutocastState autocast(*holder);
      outputs = holder->fn(inputs);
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
  holder->cpu_autocast = at::autocast::is_cpu_enabled();
  holder->gpu_autocast = at::autocast::is_enabled();
  holder->cpu_dtype = at::autocast::get_autocast_cpu_dtype();
  holder->gpu_dtype = at::autocast::get_autocast_gpu_dtype();
  return CheckpointFunction::apply(holder, at::TensorList(inputs));
}

}  // namespace texture::diffusion
