// Reading the reference fixtures' case files (inputs and expected outputs of one call in one
// safetensors file) as torch tensors, for the `debug run` fixture runners and the tests.
#pragma once

#include <memory>
#include <string>

#include <ATen/Tensor.h>

#include "io/safetensors.h"

namespace texture::diffusion {

class CaseFile {
 public:
  explicit CaseFile(const std::string& path);
  bool has(const std::string& name) const { return file_->find(name) != nullptr; }
  // A copy on the CPU: floating tensors as `float_dtype`, integers as int64. Error naming the
  // case file when absent.
  at::Tensor tensor(const std::string& name, c10::ScalarType float_dtype = c10::kFloat) const;
  std::int64_t integer(const std::string& name) const;  // a [1] (or scalar) integer tensor
  double number(const std::string& name) const;         // a [1] (or scalar) number
  // The fixture's suggested tolerance (__metadata__ "atol.NAME"); `fallback` when absent.
  double atol(const std::string& name, double fallback = -1) const;
  const SafetensorsFile& file() const { return *file_; }
  const std::string& path() const { return file_->path(); }

 private:
  std::shared_ptr<SafetensorsFile> file_;
};

double max_abs_diff(const at::Tensor& a, const at::Tensor& b);  // +inf on a shape mismatch

}  // namespace texture::diffusion
