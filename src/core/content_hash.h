// Content fingerprints that tell "the same file" from "a changed file": run
// folders record the mesh they paint, and concepts the base model they were
// learnt from. FNV-1a 64 is enough for that (a changed file, not an attacker)
// and needs no crypto library; the text form names the function, so a stronger
// one can be added later without misreading old records.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace texture {

class Fnv1a64 {
 public:
  void feed(const void* data, std::size_t n);
  void feed(const std::string& s) { feed(s.data(), s.size()); }
  std::uint64_t value() const { return h_; }
  std::string hex() const;  // "fnv1a64:0123456789abcdef"

 private:
  std::uint64_t h_ = 1469598103934665603ull;
};

// The hash of a whole file's bytes ("fnv1a64:..."); Error naming the file when
// it cannot be read.
std::string file_content_hash(const std::string& path);

}  // namespace texture
