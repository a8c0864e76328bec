// The photo options `texture learn --images` and `texture dataset --images` share. Torch-free:
// the torch-free `dataset` command parses them; what loads the networks for them is in
// cli/photo_inputs.h.
#pragma once

#include <string>
#include <vector>

namespace texture::cli {

struct PhotoArgs {
  std::vector<std::string> images;      // --images DIR|IMG...
  std::string masks_dir;                // --masks DIR
  std::string saliency_model;           // --saliency-model DIR
  std::vector<std::string> directions;  // --direction WORD=PHOTO
  std::string dtype = "fp32", device = "auto";
  bool quiet = false;
};

}  // namespace texture::cli
