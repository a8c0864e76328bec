// libFuzzer target for load_mesh, the entry point every command uses. The input is written to
// a file (load_mesh reads files: OBJ materials and glTF buffers are resolved beside it) with
// the extension chosen by the first byte. Any texture::Error is an expected outcome; a crash,
// an ASan report, a leak or a hang is a bug.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include "core/error.h"
#include "fuzz/mesh_format.h"
#include "io/mesh_io.h"

namespace fs = std::filesystem;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  if (size < 1) return 0;
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("texture-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d;
  }();
  const fs::path path = dir / (std::string("input") + texture::fuzz::kMeshExtensions[data[0] % texture::fuzz::kMeshFormats]);
  if (std::FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data + 1, 1, size - 1, f);
    std::fclose(f);
  } else {
    return 0;
  }
  try {
    texture::load_mesh(path.string());
  } catch (const texture::Error&) {
  }
  std::error_code ec;
  fs::remove(path, ec);
  return 0;
}
