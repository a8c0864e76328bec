// Turning images and binary arrays into what a self-contained page can hold:
// base64 and data: URIs. View images are downscaled (area averaging by halving)
// and stored as JPEG, so a 10-view report stays small enough to mail; the atlas
// the viewer samples stays a lossless PNG.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "image/image.h"

namespace texture::report {

std::string base64(const void* data, std::size_t size);
template <typename T>
std::string base64(const std::vector<T>& values) {
  return base64(values.data(), values.size() * sizeof(T));
}

// Halves the image (2x2 averages) while its longer side is more than
// `max_side`.
Image downscale_to(const Image& image, int max_side);

std::string png_data_uri(const Image& image);
std::string jpeg_data_uri(const Image& image, int quality = 85);
// An image file as a small JPEG thumbnail (longer side <= max_side); empty when
// the file is missing or does not decode (a report shows what it can).
std::string thumbnail_data_uri(const std::filesystem::path& path, int max_side);

}  // namespace texture::report
