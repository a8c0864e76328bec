#include "nn/tools/case_file.h"

#include <cmath>
#include <limits>

#include <ATen/ATen.h>

#include "core/error.h"
#include "nn/diffusion/weights.h"

namespace texture::diffusion {

CaseFile::CaseFile(const std::string& path) : file_(SafetensorsFile::open(path)) {}

at::Tensor CaseFile::tensor(const std::string& name, c10::ScalarType float_dtype) const {
  return tensor_from_view(file_->get(name), float_dtype);
}

std::int64_t CaseFile::integer(const std::string& name) const {
  const auto v = file_->get(name).to_i64();
  if (v.size() != 1) fail_file(path(), "'" + name + "' is not a single number");
  return v[0];
}

double CaseFile::number(const std::string& name) const {
  const auto v = file_->get(name).to_f64();
  if (v.size() != 1) fail_file(path(), "'" + name + "' is not a single number");
  return v[0];
}

double CaseFile::atol(const std::string& name, double fallback) const {
  const auto it = file_->metadata().find("atol." + name);
  if (it == file_->metadata().end()) return fallback;
  try {
    return std::stod(it->second);
  } catch (const std::exception&) {
    fail_file(path(), "metadata atol." + name + " is not a number");
  }
}

double max_abs_diff(const at::Tensor& a, const at::Tensor& b) {
  if (a.sizes() != b.sizes()) return std::numeric_limits<double>::infinity();
  if (a.numel() == 0) return 0;
  const auto d = (a.to(at::kDouble) - b.to(at::kDouble)).abs();
  if (d.isnan().any().item<bool>()) return std::numeric_limits<double>::infinity();
  return d.max().item<double>();
}

}  // namespace texture::diffusion
