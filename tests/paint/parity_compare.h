// Compares a component's outputs with a reference case: every tensor the case's __metadata__
// gives a tolerance for (atol.NAME) must be present with the same shape and within it
// (0 = exactly). Shared by the library parity tests and the `texture debug run` CLI tests.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <set>
#include <string>

#include "io/safetensors.h"
#include "support/test_support.h"

namespace texture::test {

inline std::filesystem::path texture_case(const std::string& rel) { return reference_dir() / "texture" / rel; }

// Returns the number of tensors compared; records a gtest failure for each mismatch.
inline int expect_matches_reference(const SafetensorsFile& expected, const SafetensorsFile& actual,
                                    const std::set<std::string>& skip = {}) {
  int compared = 0;
  for (const auto& [key, value] : expected.metadata()) {
    if (key.rfind("atol.", 0) != 0) continue;
    const std::string name = key.substr(5);
    if (skip.count(name)) continue;
    const TensorView* e = expected.find(name);
    if (!e) continue;
    const TensorView* a = actual.find(name);
    if (!a) {
      ADD_FAILURE() << expected.path() << ": output " << name << " is missing";
      continue;
    }
    if (a->shape != e->shape) {
      ADD_FAILURE() << name << ": shape differs";
      continue;
    }
    const double atol = std::stod(value);
    const auto ev = e->to_f64();
    const auto av = a->to_f64();
    double worst = 0;
    std::size_t bad = 0, worst_at = 0;
    for (std::size_t i = 0; i < ev.size(); ++i) {
      const double d = std::fabs(ev[i] - av[i]);
      if (!(d <= atol)) ++bad;
      if (!(d <= worst)) {
        worst = std::isnan(d) ? INFINITY : d;
        worst_at = i;
      }
    }
    EXPECT_EQ(bad, 0u) << expected.path() << ": " << name << ": " << bad << " of " << ev.size()
                       << " values beyond atol " << atol << ", worst " << worst << " at " << worst_at;
    ++compared;
  }
  return compared;
}

}  // namespace texture::test
