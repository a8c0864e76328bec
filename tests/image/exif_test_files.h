// Test photos as phones write them: a JPEG (stb_image_write, implemented in image_io.cpp) with
// an EXIF APP1 segment whose IFD0 holds only the Orientation tag. Shared by the image tests and
// the CLI tests that read photos.
#pragma once

#include <stb_image_write.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <vector>

#include "image/image.h"

namespace texture::test {

inline std::vector<unsigned char> jpeg_bytes(const Image& im) {
  std::vector<unsigned char> pixels(im.data.size());
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    const float v = im.data[i] < 0.f ? 0.f : im.data[i] > 1.f ? 1.f : im.data[i];
    pixels[i] = static_cast<unsigned char>(v * 255.f + 0.5f);
  }
  std::vector<unsigned char> out;
  stbi_write_jpg_to_func(
      [](void* ctx, void* data, int size) {
        auto* o = static_cast<std::vector<unsigned char>*>(ctx);
        o->insert(o->end(), static_cast<unsigned char*>(data), static_cast<unsigned char*>(data) + size);
      },
      &out, im.width, im.height, im.channels, pixels.data(), 95);
  return out;
}

// `jpeg` with an APP1 segment (big-endian TIFF, Orientation = `orientation`) right after SOI.
inline std::vector<unsigned char> with_exif_orientation(std::vector<unsigned char> jpeg, int orientation) {
  const std::vector<unsigned char> app1 = {0xFF, 0xE1,
                                           0x00, 34,  // APP1, length 34 (itself included)
                                           'E',  'x',
                                           'i',  'f',
                                           0,    0,  // Exif header
                                           'M',  'M',
                                           0x00, 0x2A,
                                           0,    0,
                                           0,    8,     // TIFF header: big-endian, IFD0 at 8
                                           0x00, 0x01,  // one entry
                                           0x01, 0x12,
                                           0x00, 0x03,
                                           0,    0,
                                           0,    1,  // Orientation, SHORT, 1 value
                                           0x00, static_cast<unsigned char>(orientation),
                                           0,    0,  // the value (padded to 4 bytes)
                                           0,    0,
                                           0,    0};  // no next IFD
  jpeg.insert(jpeg.begin() + 2, app1.begin(), app1.end());
  return jpeg;
}

inline void write_jpeg_with_orientation(const std::filesystem::path& path, const Image& stored, int orientation) {
  const auto bytes = with_exif_orientation(jpeg_bytes(stored), orientation);
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), bytes.size());
}

}  // namespace texture::test
