#include "nn/training/adamw8bit.h"

#include <algorithm>
#include <cstring>

#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include "core/error.h"
#include "io/safetensors.h"
#include "nn/training/blockwise8.h"

namespace texture::training {
namespace {

std::int64_t block_count(std::int64_t n) { return (n + kQuantBlock - 1) / kQuantBlock; }

std::vector<std::int64_t> shape_of(const at::Tensor& t) { return {t.sizes().begin(), t.sizes().end()}; }

DType file_dtype(const at::Tensor& t) {
  switch (t.scalar_type()) {
    case at::kFloat: return DType::F32;
    case at::kByte: return DType::U8;
    default: fail("adamw8bit: unexpected state dtype");
  }
}

}  // namespace

BlockwiseAdamW::BlockwiseAdamW(std::vector<at::Tensor> params, const BlockwiseAdamWOptions& options)
    : params_(std::move(params)), options_(options) {
  states_.resize(params_.size());
  for (std::size_t i = 0; i < params_.size(); ++i) {
    const at::Tensor& p = params_[i];
    if (!p.device().is_cpu() || p.scalar_type() != at::kFloat || !p.is_contiguous())
      fail("adamw8bit: parameter " + std::to_string(i) +
           " is not a contiguous float32 CPU tensor (the 8-bit optimizer runs on the CPU; use transfer.optimizer "
           "adamw on CUDA)");
    State& s = states_[i];
    const std::int64_t n = p.numel();
    s.quantized = n >= options_.min_8bit_size;
    if (s.quantized) {
      s.m = at::full({n}, zero_code(true), at::TensorOptions().dtype(at::kByte));
      s.v = at::full({n}, zero_code(false), at::TensorOptions().dtype(at::kByte));
      s.m_absmax = at::zeros({block_count(n)}, at::kFloat);
      s.v_absmax = at::zeros({block_count(n)}, at::kFloat);
    } else {
      s.m = at::zeros({n}, at::kFloat);
      s.v = at::zeros({n}, at::kFloat);
    }
  }
}

void BlockwiseAdamW::step(float grad_scale) {
  AdamWStep k;
  k.lr = static_cast<float>(options_.lr);
  k.beta1 = static_cast<float>(options_.beta1);
  k.beta2 = static_cast<float>(options_.beta2);
  k.eps = static_cast<float>(options_.eps);
  k.weight_decay = static_cast<float>(options_.weight_decay);
  k.grad_scale = grad_scale;
  for (std::size_t i = 0; i < params_.size(); ++i) {
    at::Tensor& p = params_[i];
    const at::Tensor& g_full = p.grad();
    if (!g_full.defined()) continue;
    if (g_full.scalar_type() != at::kFloat && g_full.scalar_type() != at::kBFloat16)
      fail("adamw8bit: parameter " + std::to_string(i) + " has a gradient that is neither float32 nor bfloat16");
    if (g_full.numel() != p.numel()) fail("adamw8bit: parameter " + std::to_string(i) + "'s gradient has another size");
    State& s = states_[i];
    const bool bf16 = g_full.scalar_type() == at::kBFloat16;
    // bfloat16 gradients of a float32-state parameter (small) become float32 at once; those of
    // an 8-bit one block by block, in the loop below.
    const at::Tensor g = bf16 && !s.quantized ? g_full.to(at::kFloat).contiguous() : g_full.contiguous();
    k.step = ++s.step;  // per parameter: a skipped one does not advance
    float* param = p.data_ptr<float>();
    const std::int64_t n = p.numel();
    if (!s.quantized) {
      adamw_update(param, g.data_ptr<float>(), n, s.m.data_ptr<float>(), s.v.data_ptr<float>(), k);
      continue;
    }
    const float* grad = bf16 ? nullptr : g.data_ptr<float>();
    const c10::BFloat16* grad16 = bf16 ? g.data_ptr<c10::BFloat16>() : nullptr;
    std::uint8_t* mq = s.m.data_ptr<std::uint8_t>();
    std::uint8_t* vq = s.v.data_ptr<std::uint8_t>();
    float* ma = s.m_absmax.data_ptr<float>();
    float* va = s.v_absmax.data_ptr<float>();
    at::parallel_for(0, block_count(n), 1, [&](std::int64_t begin, std::int64_t end) {
      float widened[kQuantBlock];
      for (std::int64_t b = begin; b < end; ++b) {
        const std::int64_t o = b * kQuantBlock, len = std::min(kQuantBlock, n - o);
        const float* gb = grad ? grad + o : widened;
        if (!grad)
          for (std::int64_t j = 0; j < len; ++j) widened[j] = static_cast<float>(grad16[o + j]);  // exact
        adamw_update_block8(param + o, gb, len, mq + o, ma + b, vq + o, va + b, k);
      }
    });
  }
}

void BlockwiseAdamW::save(const std::string& path) const {
  SafetensorsWriter w;
  std::vector<std::int64_t> steps;
  for (const auto& s : states_) steps.push_back(s.step);
  w.add_i64("step", {static_cast<std::int64_t>(steps.size())}, steps);
  for (std::size_t i = 0; i < states_.size(); ++i) {
    const State& s = states_[i];
    const std::string key = std::to_string(i) + ".";
    auto view = [&](const std::string& name, const at::Tensor& t) {
      w.add_view(key + name, file_dtype(t), shape_of(t), t.data_ptr(), t.nbytes());
    };
    view("exp_avg", s.m);
    view("exp_avg_sq", s.v);
    if (s.quantized) {
      view("exp_avg_absmax", s.m_absmax);
      view("exp_avg_sq_absmax", s.v_absmax);
    }
  }
  w.set_metadata("format", "texture-adamw8bit");
  w.set_metadata("block_size", std::to_string(kQuantBlock));
  w.set_metadata("parameters", std::to_string(states_.size()));
  w.write(path);
}

void BlockwiseAdamW::load(const std::string& path) {
  const auto file = SafetensorsFile::open(path);
  const auto& meta = file->metadata();
  auto meta_is = [&](const char* key, const std::string& value) {
    const auto it = meta.find(key);
    return it != meta.end() && it->second == value;
  };
  if (!meta_is("format", "texture-adamw8bit")) fail_file(path, "is not an adamw8bit optimizer state");
  if (!meta_is("block_size", std::to_string(kQuantBlock)))
    fail_file(path, "was written with another block size than " + std::to_string(kQuantBlock));
  if (!meta_is("parameters", std::to_string(states_.size())))
    fail_file(path, "holds the state of other parameters (count differs from the model's " +
                        std::to_string(states_.size()) + ")");
  const std::vector<std::int64_t> steps = file->get("step").to_i64();
  if (steps.size() != states_.size()) fail_file(path, "step: one count per parameter expected");
  for (std::size_t i = 0; i < states_.size(); ++i) {
    State& s = states_[i];
    s.step = steps[i];
    const std::string key = std::to_string(i) + ".";
    auto read = [&](const std::string& name, at::Tensor& into) {
      const TensorView* v = file->find(key + name);
      if (!v || v->dtype != file_dtype(into) || v->numel() != into.numel())
        fail_file(path, key + name + ": missing or of another size or type than parameter " + std::to_string(i) +
                            "'s state (" + (s.quantized ? "8-bit" : "float32") + ")");
      std::memcpy(into.data_ptr(), v->data, v->nbytes);
    };
    read("exp_avg", s.m);
    read("exp_avg_sq", s.v);
    if (s.quantized) {
      read("exp_avg_absmax", s.m_absmax);
      read("exp_avg_sq_absmax", s.v_absmax);
    }
  }
}

std::int64_t BlockwiseAdamW::state_bytes() const {
  std::int64_t total = 0;
  for (const auto& s : states_) {
    total += static_cast<std::int64_t>(s.m.nbytes() + s.v.nbytes());
    if (s.quantized) total += static_cast<std::int64_t>(s.m_absmax.nbytes() + s.v_absmax.nbytes());
  }
  return total;
}

}  // namespace texture::training
