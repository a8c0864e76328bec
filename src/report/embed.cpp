#include "report/embed.h"

#include <stb_image_write.h>

#include <algorithm>

#include "image/image_io.h"

namespace texture::report {
namespace {

std::vector<unsigned char> to_bytes(const Image& image) {
  std::vector<unsigned char> out(image.data.size());
  for (size_t i = 0; i < out.size(); ++i)
    out[i] = static_cast<unsigned char>(std::clamp(image.data[i], 0.f, 1.f) * 255.f + 0.5f);
  return out;
}

void append_bytes(void* context, void* data, int size) {
  auto* out = static_cast<std::vector<unsigned char>*>(context);
  const auto* p = static_cast<const unsigned char*>(data);
  out->insert(out->end(), p, p + size);
}

}  // namespace

std::string base64(const void* data, std::size_t size) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* p = static_cast<const unsigned char*>(data);
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  for (std::size_t i = 0; i < size; i += 3) {
    const std::uint32_t n = (std::uint32_t(p[i]) << 16) | (i + 1 < size ? std::uint32_t(p[i + 1]) << 8 : 0) |
                            (i + 2 < size ? std::uint32_t(p[i + 2]) : 0);
    out += table[(n >> 18) & 63];
    out += table[(n >> 12) & 63];
    out += i + 1 < size ? table[(n >> 6) & 63] : '=';
    out += i + 2 < size ? table[n & 63] : '=';
  }
  return out;
}

Image downscale_to(const Image& image, int max_side) {
  Image cur = image;
  while (std::max(cur.width, cur.height) > max_side && cur.width >= 2 && cur.height >= 2) {
    Image half(cur.width / 2, cur.height / 2, cur.channels);
    for (int y = 0; y < half.height; ++y)
      for (int x = 0; x < half.width; ++x)
        for (int c = 0; c < cur.channels; ++c)
          half.at(x, y, c) = 0.25f * (cur.at(2 * x, 2 * y, c) + cur.at(2 * x + 1, 2 * y, c) +
                                      cur.at(2 * x, 2 * y + 1, c) + cur.at(2 * x + 1, 2 * y + 1, c));
    cur = std::move(half);
  }
  return cur;
}

std::string png_data_uri(const Image& image) {
  const auto bytes = encode_png(image);
  return "data:image/png;base64," + base64(bytes.data(), bytes.size());
}

std::string jpeg_data_uri(const Image& image, int quality) {
  std::vector<unsigned char> out;
  const auto pixels = to_bytes(image);
  stbi_write_jpg_to_func(append_bytes, &out, image.width, image.height, image.channels, pixels.data(), quality);
  return "data:image/jpeg;base64," + base64(out.data(), out.size());
}

std::string thumbnail_data_uri(const std::filesystem::path& path, int max_side) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return {};
  try {
    return jpeg_data_uri(downscale_to(load_image_rgb(path.string()), max_side));
  } catch (const std::exception&) {
    return {};
  }
}

}  // namespace texture::report
