// Photos as people took them: phones store the sensor's pixels and an EXIF Orientation tag
// (1-8, TIFF/EXIF 2.3 section 4.6.4) saying how to turn them for display; stb ignores the tag,
// so a portrait photo would reach the networks lying on its side. Read by libexif
// (Debian libexif-dev).
#pragma once

#include <cstddef>
#include <string>

#include "image/image.h"

namespace texture {

// The EXIF Orientation of an image file's bytes (a JPEG's APP1 segment); 1 (as stored) when
// there is none, or it is not 1-8.
int exif_orientation(const unsigned char* bytes, std::size_t size);

// `stored` turned the way `orientation` (1-8) says it is displayed: 3 turns it by 180 degrees,
// 6 by 90 degrees clockwise, 8 by 90 degrees counter-clockwise (width and height swap); 2, 4,
// 5 and 7 add a mirror.
Image apply_exif_orientation(const Image& stored, int orientation);

// A photo file (PNG / JPEG) as displayed: load_image with its EXIF orientation applied.
// Used wherever photos come in (learn / dataset --images, texture depth / segment).
Image load_photo(const std::string& path);

}  // namespace texture
