// Between the public types of <texture/texture.h> and the library's own (internal to src/api).
#pragma once

#include <texture/texture.h>

#include <stdexcept>
#include <string>
#include <utility>

#include "geometry/mesh.h"
#include "image/image.h"
#include "render/camera.h"

struct texture::api::Mesh::Impl {
  texture::Mesh mesh;
};

namespace texture::api {

inline texture::Image to_internal(const Image& image) {
  texture::Image out;
  out.width = image.width, out.height = image.height, out.channels = image.channels;
  out.data = image.pixels;
  if (out.data.size() != static_cast<std::size_t>(out.width) * out.height * out.channels)
    throw std::runtime_error("image: " + std::to_string(image.pixels.size()) + " values for " +
                             std::to_string(image.width) + "x" + std::to_string(image.height) + "x" +
                             std::to_string(image.channels));
  return out;
}

inline Image to_public(texture::Image image) {
  Image out;
  out.width = image.width, out.height = image.height, out.channels = image.channels;
  out.pixels = std::move(image.data);
  return out;
}

inline ViewSpec to_internal(const View& v) { return ViewSpec{v.azimuth_deg, v.polar_deg, v.radius}; }
inline View to_public(const ViewSpec& v) { return View{v.azimuth_deg, v.polar_deg, v.radius}; }

}  // namespace texture::api
