// Wall-clock seconds for the timings that runs print and benchmarks record.
#pragma once

#include <chrono>

namespace texture {

using SteadyClock = std::chrono::steady_clock;

inline double seconds_since(SteadyClock::time_point start) {
  return std::chrono::duration<double>(SteadyClock::now() - start).count();
}

}  // namespace texture
