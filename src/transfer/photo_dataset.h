// The training data set of texture transfer from photos (METHOD.md s5, "From images"; the paper's
// "Texture from Images"): per photo the object mask (the photo's alpha channel, a mask file, or a
// saliency network's prediction thresholded to its largest connected component), then per sample
// a crop around the object with the paper's scale / crop augmentations, pasted on a random solid
// colour, dataset_image_size square, and the depth of that composite from a monocular depth
// estimator at the latent size. docs/TRANSFER.md "From photos" describes every choice; the
// numbers are MethodConfig::transfer photo_*.
//
// No libtorch here: the networks come in as callbacks (nn/diffusion/depth_estimator.h and
// nn/diffusion/saliency.h in the CLI, fakes in the tests).
//
// Sample k is a pure function of (seed, k): photo k mod N, every draw from a stream seeded by
// (seed, k). Training step k trains on sample k, so `texture dataset --images` writes exactly
// what the first steps of `texture learn --images` see, and a resumed run sees what an
// uninterrupted one would have.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/method_config.h"
#include "image/image.h"

namespace texture {

// Smallest side of a photo accepted: below it there is no texture to learn (and a saliency
// network's 320 px input would be mostly interpolation).
inline constexpr int kMinPhotoSide = 32;

// The object mask of a photo, H x W x 1 in [0, 1] (diffusion::SaliencyModel::predict_mask); any
// size (resized to the photo's).
using SaliencyFunction = std::function<Image(const Image& rgb)>;
// The depth conditioning of an S x S x 3 composite: latent x latent x 1 in [-1, 1]
// (diffusion::DepthEstimator::depth_map).
using DepthFunction = std::function<Image(const Image& rgb, int latent_size)>;

// The image files named by `inputs`: each a folder (its PNG / JPEG files, by name, not
// recursive) or an image file. Error for a missing path, or a folder without any PNG / JPEG.
// Files of other kinds in a folder are reported through `notes` (one line each), not silently
// dropped.
std::vector<std::string> collect_photo_paths(const std::vector<std::string>& inputs, std::vector<std::string>* notes);

struct PhotoLoadOptions {
  std::string masks_dir;  // one mask per photo, matched by file stem; "" = none
  // WORD=PHOTO labels (WORD in kConceptDirections; PHOTO a path, file name or stem of a photo).
  std::vector<std::string> directions;
  SaliencyFunction saliency;  // for photos with neither a mask file nor an alpha channel
};

// One photo, ready for sampling: the RGB (reduced once so the largest crop is about
// dataset_image_size, since training never needs more), the object's matte at the same size,
// and the matte's bounding box.
struct Photo {
  std::string path;
  std::string mask_source;                             // "alpha" | "mask file PATH" | "saliency"
  std::string direction;                               // "" = unlabelled, else a kConceptDirections word
  Image rgb;                                           // W x H x 3
  Image matte;                                         // W x H x 1 in [0, 1]
  int box_x0 = 0, box_y0 = 0, box_x1 = 0, box_y1 = 0;  // matte > 0.5: [x0, x1) x [y0, y1)
  int source_width = 0, source_height = 0;             // of the file
  float coverage = 0;                                  // object fraction of the frame
};

// Loads every photo with its mask. Errors (one line, naming the file): unreadable or tiny image
// (< kMinPhotoSide), a mask file of another size or unreadable, a photo that needs saliency when
// none is given, a bad --direction label. A photo whose mask is empty (coverage below
// photo_mask_min_coverage) or covers the frame (above photo_mask_max_coverage) is skipped, with
// a line in `warnings`; error when no photo is left.
std::vector<Photo> load_photos(const std::vector<std::string>& paths, const MethodConfig& config,
                               const PhotoLoadOptions& options, std::vector<std::string>* warnings);

// The mask of a saliency prediction (`saliency` at the photo's size): values above `threshold`,
// the largest 8-connected component only (the object; stray salient specks are dropped).
// Binary, as an Image. Exposed for the tests.
Image largest_component_mask(const Image& saliency, float threshold);

struct PhotoSample {
  std::int64_t index = 0;
  int photo = 0;          // index into the photo list
  Image image;            // S x S x 3 in [0, 1]
  Image depth;            // latent x latent x 1 in [-1, 1]
  std::string direction;  // the photo's label, "" = none
  std::array<float, 3> background{0.f, 0.f, 0.f};
  float scale = 1;                       // the object's size relative to the painting's crop framing
  float crop = 1;                        // side of the crop window (1 = no crop augmentation)
  std::array<float, 3> window{0, 0, 0};  // x0, y0, side of the square taken, in the file's pixels
};

struct PhotoDatasetOptions {
  std::uint64_t seed = 0;
  int latent_size = 0;  // 0 = dataset_image_size / 8
};

class PhotoDataset {
 public:
  // Error for no photos or invalid photo_* numbers. `depth` is needed by sample() only.
  PhotoDataset(std::vector<Photo> photos, const MethodConfig& config, const PhotoDatasetOptions& options,
               DepthFunction depth);

  int photo_count() const { return static_cast<int>(photos_.size()); }
  const std::vector<Photo>& photos() const { return photos_; }
  int latent_size() const { return latent_size_; }
  bool has_directions() const;  // any photo labelled

  // The composite of sample `index` without the depth (cheap; what sample() feeds the estimator).
  PhotoSample composite(std::int64_t index) const;
  // composite() plus the depth. Deterministic in (seed, index); any index >= 0.
  PhotoSample sample(std::int64_t index) const;

 private:
  std::vector<Photo> photos_;
  MethodConfig config_;
  PhotoDatasetOptions options_;
  DepthFunction depth_;
  std::vector<Image> premultiplied_;  // rgb x matte per photo: edges blend with the new background only
  int latent_size_ = 0;
};

}  // namespace texture
