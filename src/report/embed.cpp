#include "report/embed.h"

#include <stb_image_write.h>

#include <algorithm>
#include <map>
#include <mutex>
#include <tuple>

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
  // The run page is rewritten after every view and shows every earlier view's images: without
  // this cache, view n decodes and re-encodes 5 n PNGs. Keyed by the file's time and size, so a
  // rewritten image (a resumed view) is encoded again.
  using Key = std::tuple<std::string, int, std::filesystem::file_time_type, std::uintmax_t>;
  static std::mutex mutex;
  static std::map<Key, std::string> cache;
  std::error_code time_ec, size_ec;
  const auto time = std::filesystem::last_write_time(path, time_ec);
  const auto size = std::filesystem::file_size(path, size_ec);
  const bool cacheable = !time_ec && !size_ec;
  const Key key{path.string(), max_side, time, size};
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (cacheable) {
      const auto it = cache.find(key);
      if (it != cache.end()) return it->second;
    }
  }
  std::string uri;
  try {
    uri = jpeg_data_uri(downscale_to(load_image_rgb(path.string()), max_side));
  } catch (const std::exception&) {
    return {};
  }
  if (cacheable) {
    std::lock_guard<std::mutex> lock(mutex);
    cache.emplace(key, uri);
  }
  return uri;
}

}  // namespace texture::report
