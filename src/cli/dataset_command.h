// What the two halves of `texture dataset` share. The half for a textured mesh is torch-free
// (cmd_dataset.cpp, in both binaries); the half for photos needs the depth and saliency networks
// (cmd_dataset_photos.cpp, in texture-nn only), which installs itself as photo_dataset_runner().
// The front end, which has no runner, hands a photo command line to texture-nn.
#pragma once

#include <cstdint>
#include <string>

#include "cli/photo_args.h"
#include "core/method_config.h"
#include "image/image.h"

namespace texture::cli {

struct DatasetArgs {
  std::string mesh, out, up = "y", config;
  int images_per_direction = 0;  // 0 = transfer.dataset_images_per_direction
  std::uint64_t seed = 0;
  bool allow_external_files = false;
  PhotoArgs photos;
  std::string depth_model, depth_estimator;
  int samples_per_photo = 8;
};

using PhotoDatasetRunner = void (*)(const DatasetArgs& args, const MethodConfig& config);
PhotoDatasetRunner& photo_dataset_runner();  // null in the torch-free front end

// Contact sheet layout: the first few samples of each direction, as small thumbnails.
constexpr int kSheetColumns = 8;
constexpr int kThumbSize = 128;
constexpr int kSheetGap = 4;

// "NNNN_NAME", the index padded to at least four digits (more when `count` needs them).
std::string sample_stem(int index, int count, const std::string& name);

// Pastes `image`, area-averaged down to `thumb` pixels, into the sheet's cell (column, row).
void paste_thumbnail(Image& sheet, const Image& image, int thumb, int column, int row);

}  // namespace texture::cli
