#include "image/image_header.h"

#include <cstdio>
#include <vector>

#define STBI_NO_STDIO
#include <stb_image.h>

#include "core/error.h"
#include "core/file_util.h"

namespace texture {

ImageHeader read_image_header(const std::string& path) {
  require_regular_file(path);
  // PNG and most JPEG headers lie in the first 64 KiB; a JPEG whose frame header follows longer
  // EXIF / ICC segments is read whole.
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) fail_file(path, "cannot open");
  std::vector<unsigned char> head(1 << 16);
  const size_t n = std::fread(head.data(), 1, head.size(), f);
  const bool whole = std::fgetc(f) == EOF;
  std::fclose(f);
  ImageHeader h;
  if (n > 0 && stbi_info_from_memory(head.data(), static_cast<int>(n), &h.width, &h.height, &h.channels)) return h;
  if (!whole) {
    const std::vector<std::uint8_t> bytes = read_file_bytes(path, 1ull << 30);
    if (stbi_info_from_memory(bytes.data(), static_cast<int>(bytes.size()), &h.width, &h.height, &h.channels)) return h;
  }
  fail_file(path, "not a readable image");
}

}  // namespace texture
