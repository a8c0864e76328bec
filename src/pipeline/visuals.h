// Pictures a person looks at instead of reading numbers: depth maps and turntable strips
// (the trimap overlay lives with the trimap, paint/trimap.h). Plain image maths, no models.
#pragma once

#include <vector>

#include "image/image.h"

namespace texture {

// One-channel [0,1] values (depth, z-normals) as a grey image; 0 stays black.
Image grey_image(const std::vector<float>& values, int width, int height);

// Frames side by side (all the same size) on one strip.
Image horizontal_strip(const std::vector<Image>& frames);

}  // namespace texture
