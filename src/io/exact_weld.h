// Welding by exact equality of float coordinates, for the mesh readers.
#pragma once

#include <cstdint>
#include <cstring>
#include <vector>

namespace texture {

// Exact-equality welding (+0 and -0 are the same position) in an open-addressing table of output
// ids; the key is read back from the output array, so the table holds 4 bytes a slot. A node-based
// std::unordered_map cost more than parsing at a million faces.
template <int N>
class ExactWeld {
 public:
  explicit ExactWeld(size_t capacity_hint) {
    size_t size = 16;
    while (size < 2 * capacity_hint) size *= 2;
    slots_.assign(size, -1);
    mask_ = size - 1;
  }
  // The id of `value` in `out`, appended when new.
  template <typename Vec>
  int find_or_add(const Vec& value, std::vector<Vec>& out) {
    std::uint32_t bits[N];
    for (int i = 0; i < N; ++i) {
      const float x = value[i] == 0.f ? 0.f : value[i];
      std::memcpy(&bits[i], &x, 4);
    }
    std::uint64_t h = 1469598103934665603ull;
    for (const std::uint32_t b : bits) h = (h ^ b) * 1099511628211ull;
    h ^= h >> 29;
    for (size_t slot = h & mask_;; slot = (slot + 1) & mask_) {
      const int id = slots_[slot];
      if (id < 0) {
        slots_[slot] = static_cast<int>(out.size());
        out.push_back(value);
        return slots_[slot];
      }
      bool same = true;
      for (int i = 0; i < N && same; ++i) {
        const float y = out[id][i] == 0.f ? 0.f : out[id][i];
        std::uint32_t b;
        std::memcpy(&b, &y, 4);
        same = b == bits[i];
      }
      if (same) return id;
    }
  }

 private:
  std::vector<int> slots_;
  size_t mask_ = 0;
};

}  // namespace texture
