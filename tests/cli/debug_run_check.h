// Shared by the CLI tests of `texture debug run ...`: run one component on a reference case and
// compare every named output with the case, within the case's own tolerance ("atol.NAME").
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "io/safetensors.h"
#include "support/test_support.h"

namespace texture::test {

inline double max_abs_diff(const TensorView& a, const TensorView& b) {
  if (a.shape != b.shape) return INFINITY;
  const auto x = a.to_f64(), y = b.to_f64();
  double m = 0;
  for (std::size_t i = 0; i < x.size(); ++i) m = std::max(m, std::abs(x[i] - y[i]));
  return m;
}

inline double atol_of(const SafetensorsFile& f, const std::string& name) {
  return std::stod(f.metadata().at("atol." + name));
}

// `texture debug run COMPONENT --model MODEL --case CASE -o OUT`, then every output in float32
// within the case's atol.
inline void check_debug_run(const std::string& component, const std::filesystem::path& model,
                            const std::filesystem::path& case_path, const std::vector<std::string>& outputs,
                            const std::map<std::string, double>& atol_scale = {}) {
  const auto out = temp_dir("cli_debug_run_" + component) / "out.safetensors";
  const auto r = run_cli("debug run " + component + " --model " + shell_quote(model.string()) + " --case " +
                         shell_quote(case_path.string()) + " -o " + shell_quote(out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto got = SafetensorsFile::open(out.string());
  auto expected = SafetensorsFile::open(case_path.string());
  for (const auto& name : outputs) {
    ASSERT_NE(got->find(name), nullptr) << name;
    EXPECT_EQ(got->get(name).dtype, DType::F32);
    EXPECT_LE(max_abs_diff(got->get(name), expected->get(name)),
              (atol_scale.count(name) ? atol_scale.at(name) : 1.0) * atol_of(*expected, name))
        << component << " " << name;
  }
}

}  // namespace texture::test
