// stb is the decoder / encoder (Debian libstb-dev); this file is its only implementation unit
// for stb_image and stb_image_write.
#include "image/image_io.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

// stb is third-party code compiled here; its own warnings are not ours to fix.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-function"
#define STB_IMAGE_IMPLEMENTATION
#define STBI_NO_STDIO  // every read goes through read_file_bytes (checked, no directories)
#define STBI_FAILURE_USERMSG
#include <stb_image.h>
#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STBI_WRITE_NO_STDIO
#include <stb_image_write.h>
#pragma GCC diagnostic pop

#include "core/error.h"
#include "core/file_util.h"

namespace texture {
namespace {

// The header's size and channels, refused with the decoder's messages when stb cannot read it or
// the dimensions are absurd (before stb allocates for them).
ImageHeader checked_header(const unsigned char* bytes, size_t size, const std::string& name) {
  if (size == 0) fail_file(name, "empty image file");
  if (size > static_cast<size_t>(std::numeric_limits<int>::max())) fail_file(name, "image file is too large");
  int w = 0, h = 0, c = 0;
  const int len = static_cast<int>(size);
  if (!stbi_info_from_memory(bytes, len, &w, &h, &c)) {
    // stb refuses headers whose pixel count overflows its int arithmetic without saying so;
    // for PNG the IHDR dimensions are easy to read and make the message precise.
    static const unsigned char kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (size >= 24 && std::equal(kPngSignature, kPngSignature + 8, bytes)) {
      auto be32 = [&](size_t at) {
        return (std::uint32_t(bytes[at]) << 24) | (std::uint32_t(bytes[at + 1]) << 16) |
               (std::uint32_t(bytes[at + 2]) << 8) | std::uint32_t(bytes[at + 3]);
      };
      const std::uint32_t pw = be32(16), ph = be32(20);
      if (pw > static_cast<std::uint32_t>(kMaxImageDimension) || ph > static_cast<std::uint32_t>(kMaxImageDimension))
        fail_file(name, "image dimensions " + std::to_string(pw) + "x" + std::to_string(ph) + " exceed the limit of " +
                            std::to_string(kMaxImageDimension));
    }
    fail_file(name, std::string("not a readable image (") + stbi_failure_reason() + ")");
  }
  if (w <= 0 || h <= 0) fail_file(name, "image has zero size");
  if (w > kMaxImageDimension || h > kMaxImageDimension)
    fail_file(name, "image dimensions " + std::to_string(w) + "x" + std::to_string(h) + " exceed the limit of " +
                        std::to_string(kMaxImageDimension));
  return {w, h, c};
}

// Decodes with the channel count as stored (desired == 0) or forced (1-4).
Image decode(const unsigned char* bytes, size_t size, const std::string& name, int desired) {
  const ImageHeader header = checked_header(bytes, size, name);
  int w = header.width, h = header.height, c = header.channels;
  const int len = static_cast<int>(size);
  unsigned char* pixels = stbi_load_from_memory(bytes, len, &w, &h, &c, desired);
  if (!pixels) fail_file(name, std::string("cannot decode image (") + stbi_failure_reason() + ")");
  const int channels = desired ? desired : c;
  Image image(w, h, channels);
  const size_t n = image.data.size();
  for (size_t i = 0; i < n; ++i) image.data[i] = pixels[i] / 255.f;
  stbi_image_free(pixels);
  return image;
}

Image load(const std::string& path, int desired) {
  // 1 GiB: far beyond any 16384^2 PNG / JPEG a real texture needs.
  const auto bytes = read_file_bytes(path, 1ull << 30);
  return decode(bytes.data(), bytes.size(), path, desired);
}

void append_bytes(void* context, void* data, int size) {
  auto* out = static_cast<std::vector<unsigned char>*>(context);
  const auto* p = static_cast<const unsigned char*>(data);
  out->insert(out->end(), p, p + size);
}

}  // namespace

Image load_image(const std::string& path) { return load(path, 0); }
Image load_image_rgb(const std::string& path) { return load(path, 3); }

ImageHeader read_image_header(const std::string& path) {
  const auto bytes = read_file_bytes(path, 1ull << 30);
  return checked_header(bytes.data(), bytes.size(), path);
}

Image decode_image(const unsigned char* bytes, size_t size, const std::string& name) {
  return decode(bytes, size, name, 0);
}

std::vector<unsigned char> encode_png(const Image& image) {
  if (image.width <= 0 || image.height <= 0 || image.channels < 1 || image.channels > 4 ||
      image.data.size() != static_cast<size_t>(image.width) * image.height * image.channels)
    fail("cannot encode a PNG from an image of " + std::to_string(image.width) + "x" + std::to_string(image.height) +
         "x" + std::to_string(image.channels));
  std::vector<unsigned char> pixels(image.data.size());
  for (size_t i = 0; i < pixels.size(); ++i) {
    const float v = image.data[i];
    // NaN maps to 0: a broken texel must not poison the file.
    const float clamped = std::isnan(v) ? 0.f : std::min(1.f, std::max(0.f, v));
    pixels[i] = static_cast<unsigned char>(clamped * 255.f + 0.5f);
  }
  std::vector<unsigned char> out;
  if (!stbi_write_png_to_func(append_bytes, &out, image.width, image.height, image.channels, pixels.data(),
                              image.width * image.channels))
    fail("PNG encoding failed");
  return out;
}

void save_png(const std::string& path, const Image& image) {
  std::vector<unsigned char> bytes;
  try {
    bytes = encode_png(image);
  } catch (const Error& e) {
    fail_file(path, e.what());
  }
  write_file_atomically(path, bytes.data(), bytes.size());
}

}  // namespace texture
