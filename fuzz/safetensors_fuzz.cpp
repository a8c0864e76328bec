// libFuzzer target: any byte string is parsed as a whole safetensors file image. Valid or
// not, parsing must end in a result or a texture::Error, never a crash or an out-of-bounds
// read (ASan/UBSan builds check the latter). Every tensor of an accepted file is converted,
// so the views' bounds are exercised too.
#include <cstddef>
#include <cstdint>

#include "core/error.h"
#include "io/safetensors.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto contents = texture::parse_safetensors(data, size, "fuzz");
    double sum = 0;
    for (const auto& t : contents.tensors)
      for (double v : t.to_f64()) sum += v;
    (void)sum;
  } catch (const texture::Error&) {
  }
  return 0;
}
