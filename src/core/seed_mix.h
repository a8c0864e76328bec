// Deriving independent random streams from a user seed: splitmix64 (Steele, Lea, Flood 2014),
// whose output bits depend on every input bit, so neighbouring seeds / steps / indices give
// unrelated streams. Written here because it is four lines and no packaged library exposes it.
#pragma once

#include <cstdint>

namespace texture {

inline constexpr std::uint64_t kGoldenGamma = 0x9E3779B97F4A7C15ull;

// splitmix64's output function (the finaliser) alone.
inline std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// One splitmix64 step from state x.
inline std::uint64_t splitmix64(std::uint64_t x) { return mix64(x + kGoldenGamma); }

}  // namespace texture
