// Image files: PNG and JPEG in, PNG out (stb). Colour convention (see image/image.h): 8-bit
// sRGB-encoded on disk, the same encoded values as floats in [0, 1] in memory.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "image/image.h"

namespace texture {

// Largest width or height accepted (checked from the header before decoding).
constexpr int kMaxImageDimension = 16384;

// PNG / JPEG (anything stb decodes), channels 1-4 as stored. 16-bit PNGs are reduced to 8 bits.
Image load_image(const std::string& path);
// The same, forced to 3 channels (grey is replicated, alpha dropped).
Image load_image_rgb(const std::string& path);
struct ImageHeader {
  int width = 0, height = 0, channels = 0;
};
// The size from the header only, with load_image's checks and messages (empty, unreadable,
// zero or absurd dimensions): for `texture info`, which says "textured" without decoding.
ImageHeader read_image_header(const std::string& path);
// Decodes an image held in memory (e.g. embedded in a GLB); `name` is used in error messages.
Image decode_image(const unsigned char* bytes, size_t size, const std::string& name);

// 8-bit PNG, written atomically; values are clamped to [0, 1] and rounded (x * 255 + 0.5).
void save_png(const std::string& path, const Image& image);
// The PNG file's bytes, for embedding (GLB).
std::vector<unsigned char> encode_png(const Image& image);

}  // namespace texture
