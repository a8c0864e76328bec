#include "core/content_hash.h"

#include <cstdio>
#include <fstream>
#include <vector>

#include "core/error.h"

namespace texture {

void Fnv1a64::feed(const void* data, std::size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) h_ = (h_ ^ p[i]) * 1099511628211ull;
}

std::string Fnv1a64::hex() const {
  char text[32];
  std::snprintf(text, sizeof text, "fnv1a64:%016llx", static_cast<unsigned long long>(h_));
  return text;
}

std::string file_content_hash(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail_file(path, "cannot be read");
  Fnv1a64 h;
  std::vector<char> buffer(1 << 20);
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    h.feed(buffer.data(), static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) fail_file(path, "read error");
  return h.hex();
}

}  // namespace texture
