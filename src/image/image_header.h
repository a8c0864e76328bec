// An image file's size without decoding it: for commands that only say what a file holds (`texture
// info` reports "textured" without paying for a 4k PNG decode).
#pragma once

#include <string>

namespace texture {

struct ImageHeader {
  int width = 0, height = 0, channels = 0;
};

// Throws Error naming the file when it is missing or not an image stb can read.
ImageHeader read_image_header(const std::string& path);

}  // namespace texture
