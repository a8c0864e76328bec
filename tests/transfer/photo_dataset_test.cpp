// The photo data set with fake networks (callbacks): samples are a pure
// function of (seed, k), the object masks come from the alpha channel, a mask
// file or the saliency callback's largest component, the scale / crop
// augmentations frame the object as configured, and bad photos are errors or
// skipped with a warning.
#include "transfer/photo_dataset.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "image/image_io.h"
#include "support/test_support.h"

namespace texture {
namespace {
namespace fs = std::filesystem;

constexpr float kGrey = 0.5f;

bool in_disc(int x, int y, int w, int h, float radius) {
  const float dx = x + 0.5f - 0.5f * w, dy = y + 0.5f - 0.5f * h;
  return dx * dx + dy * dy <= radius * radius;
}

// A photo of a textured disc (red / blue stripes) on plain grey; with alpha =
// the disc.
Image disc_photo(int w, int h, float radius, bool alpha) {
  Image img(w, h, alpha ? 4 : 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool disc = in_disc(x, y, w, h, radius);
      const bool stripe = (x / 4) % 2 == 0;
      img.at(x, y, 0) = disc ? (stripe ? 0.9f : 0.1f) : kGrey;
      img.at(x, y, 1) = disc ? 0.2f : kGrey;
      img.at(x, y, 2) = disc ? (stripe ? 0.1f : 0.9f) : kGrey;
      if (alpha) img.at(x, y, 3) = disc ? 1.f : 0.f;
    }
  return img;
}

Image disc_mask(int w, int h, float radius) {
  Image m(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.at(x, y) = in_disc(x, y, w, h, radius) ? 1.f : 0.f;
  return m;
}

MethodConfig small_config() {
  MethodConfig c;
  c.transfer.dataset_image_size = 64;
  return c;
}

// Fake depth: the composite's mean brightness per latent pixel (so it depends
// on the image).
Image fake_depth(const Image& rgb, int latent) {
  Image d(latent, latent, 1);
  const int f = rgb.width / latent;
  for (int y = 0; y < latent; ++y)
    for (int x = 0; x < latent; ++x) {
      double s = 0;
      for (int yy = 0; yy < f; ++yy)
        for (int xx = 0; xx < f; ++xx)
          for (int c = 0; c < 3; ++c) s += rgb.at(x * f + xx, y * f + yy, c);
      d.at(x, y) = static_cast<float>(2 * s / (3 * f * f) - 1);
    }
  return d;
}

std::vector<std::string> write_disc_photos(const fs::path& dir, int n, bool alpha) {
  std::vector<std::string> paths;
  for (int i = 0; i < n; ++i) {
    const auto p = (dir / ("photo" + std::to_string(i) + ".png")).string();
    save_png(p, disc_photo(96 + 16 * i, 80, 20.f + 4.f * i, alpha));
    paths.push_back(p);
  }
  return paths;
}

bool is_background(const Image& img, int x, int y, const std::array<float, 3>& bg) {
  for (int c = 0; c < 3; ++c)
    if (std::fabs(img.at(x, y, c) - bg[c]) > 1e-5f) return false;
  return true;
}

// Columns and rows of the image that hold some non-background pixel.
std::pair<int, int> object_extent(const PhotoSample& s) {
  int x0 = s.image.width, x1 = -1, y0 = s.image.height, y1 = -1;
  for (int y = 0; y < s.image.height; ++y)
    for (int x = 0; x < s.image.width; ++x)
      if (!is_background(s.image, x, y, s.background)) {
        x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
  return {x1 - x0 + 1, y1 - y0 + 1};
}

TEST(PhotoDataset, SamplesAreDeterministicInSeedAndIndex) {
  const auto dir = test::temp_dir("photo_determinism");
  const auto paths = write_disc_photos(dir, 3, true);
  const MethodConfig config = small_config();
  std::vector<std::string> warnings;
  const auto photos = load_photos(paths, config, {}, &warnings);
  EXPECT_TRUE(warnings.empty());
  ASSERT_EQ(photos.size(), 3u);
  int depth_calls = 0;
  const DepthFunction depth = [&](const Image& rgb, int latent) {
    ++depth_calls;
    return fake_depth(rgb, latent);
  };
  PhotoDatasetOptions o;
  o.seed = 5;
  const PhotoDataset a(photos, config, o, depth), b(photos, config, o, depth);
  o.seed = 6;
  const PhotoDataset other_seed(photos, config, o, depth);
  EXPECT_EQ(a.latent_size(), 8);
  for (std::int64_t k : {0, 1, 2, 3, 7, 1000}) {
    const PhotoSample s = a.sample(k), t = b.sample(k);
    EXPECT_EQ(s.photo, static_cast<int>(k % 3));
    EXPECT_EQ(s.image.width, 64);
    EXPECT_EQ(s.image.data, t.image.data) << k;
    EXPECT_EQ(s.depth.data, t.depth.data) << k;
    EXPECT_EQ(s.depth.data, fake_depth(s.image, 8).data);  // the depth is of the composite
    EXPECT_NE(s.image.data, other_seed.sample(k).image.data) << k;
    EXPECT_NE(s.image.data, a.sample(k + 3).image.data) << k;  // same photo, new augmentation
  }
  EXPECT_EQ(a.sample(4).image.data,
            b.sample(4).image.data);  // order does not matter
  EXPECT_GT(depth_calls, 0);
  EXPECT_TRUE(a.sample(0).direction.empty());
  EXPECT_FALSE(a.has_directions());
  EXPECT_THROW(a.sample(-1), Error);
}

TEST(PhotoDataset, AlphaChannelIsTheMaskAndOnlyTheObjectIsPasted) {
  const auto dir = test::temp_dir("photo_alpha");
  const auto paths = write_disc_photos(dir, 1, true);
  const MethodConfig config = small_config();
  const auto photos = load_photos(paths, config, {}, nullptr);
  ASSERT_EQ(photos.size(), 1u);
  const Photo& p = photos[0];
  EXPECT_EQ(p.mask_source, "alpha");
  EXPECT_EQ(p.rgb.channels, 3);
  EXPECT_EQ(p.matte.data, disc_mask(96, 80, 20.f).data);  // small photo: not reduced
  EXPECT_EQ(p.box_x1 - p.box_x0, 40);
  EXPECT_EQ(p.box_y1 - p.box_y0, 40);
  const PhotoDataset data(photos, config, {}, fake_depth);
  for (int k = 0; k < 6; ++k) {
    const PhotoSample s = data.composite(k);
    // The photo's grey surround never shows: where the disc is not, the
    // background colour is.
    int grey = 0, background = 0;
    for (int y = 0; y < 64; ++y)
      for (int x = 0; x < 64; ++x) {
        bool is_grey = true;
        for (int c = 0; c < 3; ++c) is_grey = is_grey && std::fabs(s.image.at(x, y, c) - kGrey) < 1e-3f;
        grey += is_grey;
        background += is_background(s.image, x, y, s.background);
      }
    EXPECT_EQ(grey, 0) << k;
    EXPECT_GT(background, 0) << k;
    EXPECT_LT(background, 64 * 64) << k;
  }
}

TEST(PhotoDataset, MaskFilesAreMatchedByStemAndWinOverSaliency) {
  const auto dir = test::temp_dir("photo_masks");
  fs::create_directories(dir / "masks");
  const auto photo = (dir / "cup.png").string();
  save_png(photo, disc_photo(96, 80, 24.f, false));
  // The mask is a smaller disc than the drawn one: the mask file decides, not
  // the picture.
  save_png((dir / "masks" / "cup.png").string(), disc_mask(96, 80, 12.f));
  int saliency_calls = 0;
  PhotoLoadOptions o;
  o.masks_dir = (dir / "masks").string();
  o.saliency = [&](const Image& rgb) {
    ++saliency_calls;
    return disc_mask(rgb.width, rgb.height, 30.f);
  };
  const auto photos = load_photos({photo}, small_config(), o, nullptr);
  ASSERT_EQ(photos.size(), 1u);
  EXPECT_EQ(saliency_calls, 0);
  EXPECT_EQ(photos[0].mask_source, "mask file " + (dir / "masks" / "cup.png").string());
  EXPECT_EQ(photos[0].matte.data, disc_mask(96, 80, 12.f).data);
  EXPECT_EQ(photos[0].box_x1 - photos[0].box_x0, 24);

  // A photo without a mask file falls back to the saliency callback.
  const auto other = (dir / "plate.png").string();
  save_png(other, disc_photo(96, 80, 24.f, false));
  const auto both = load_photos({photo, other}, small_config(), o, nullptr);
  ASSERT_EQ(both.size(), 2u);
  EXPECT_EQ(saliency_calls, 1);
  EXPECT_EQ(both[1].mask_source, "saliency");
  EXPECT_EQ(both[1].box_x1 - both[1].box_x0, 60);

  // A mask of another size is an error naming it.
  save_png((dir / "masks" / "plate.png").string(), disc_mask(50, 50, 10.f));
  try {
    load_photos({other}, small_config(), o, nullptr);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("masks/plate.png: mask is 50x50"), std::string::npos) << e.what();
  }
}

TEST(PhotoDataset, SaliencyKeepsTheLargestComponentAboveTheThreshold) {
  Image s(20, 10, 1, 0.f);
  for (int y = 2; y < 8; ++y)
    for (int x = 1; x < 7; ++x) s.at(x, y) = 0.9f;  // 36 px blob
  for (int y = 0; y < 3; ++y)
    for (int x = 15; x < 18; ++x) s.at(x, y) = 0.8f;  // 9 px speck
  s.at(10, 5) = 0.4f;                                 // below the threshold
  s.at(7, 8) = 0.7f;                                  // diagonal neighbour of the blob: joins it
  const Image m = largest_component_mask(s, 0.5f);
  int n = 0;
  for (float v : m.data) n += v > 0.5f;
  EXPECT_EQ(n, 37);
  EXPECT_EQ(m.at(7, 8), 1.f);
  EXPECT_EQ(m.at(16, 1), 0.f);
  EXPECT_EQ(m.at(10, 5), 0.f);
  EXPECT_EQ(largest_component_mask(Image(4, 4, 1, 0.2f), 0.5f).data, Image(4, 4, 1, 0.f).data);
}

TEST(PhotoDataset, ScaleAndCropFrameTheObjectAsConfigured) {
  const auto dir = test::temp_dir("photo_scale");
  const auto paths = write_disc_photos(dir, 1, true);
  MethodConfig config = small_config();
  config.transfer.photo_crop_probability = 0.f;
  config.transfer.photo_scale_min = config.transfer.photo_scale_max = 1.f;
  // Scale 1, no crop: the painting's framing, the disc's side = 64 /
  // crop_scale.
  {
    const PhotoDataset data(load_photos(paths, config, {}, nullptr), config, {}, fake_depth);
    for (int k = 0; k < 4; ++k) {
      const auto [w, h] = object_extent(data.composite(k));
      EXPECT_NEAR(w, 64 / 1.1, 2.0) << k;
      EXPECT_NEAR(h, 64 / 1.1, 2.0) << k;
    }
  }
  config.transfer.photo_scale_min = config.transfer.photo_scale_max = 0.5f;
  {
    const PhotoDataset data(load_photos(paths, config, {}, nullptr), config, {}, fake_depth);
    const PhotoSample s = data.composite(0);
    EXPECT_FLOAT_EQ(s.scale, 0.5f);
    EXPECT_NEAR(object_extent(s).first, 64 / 2.2, 2.0);
  }
  // Crop always: a part of the frame of side in [crop_min, 1] fills the image,
  // the object grows.
  config.transfer.photo_scale_min = 0.5f;
  config.transfer.photo_crop_probability = 1.f;
  config.transfer.photo_crop_min = 0.5f;
  {
    const PhotoDataset data(load_photos(paths, config, {}, nullptr), config, {}, fake_depth);
    for (int k = 0; k < 8; ++k) {
      const PhotoSample s = data.composite(k);
      EXPECT_GE(s.crop, 0.5f);
      EXPECT_LE(s.crop, 1.f);
      const int expected = static_cast<int>(std::lround(64 / 2.2 / s.crop));
      EXPECT_LE(object_extent(s).first, expected + 2) << k;
      EXPECT_NEAR(s.window[2], 40 * 1.1 / 0.5 * s.crop, 1e-3) << k;  // in the file's pixels
    }
  }
}

TEST(PhotoDataset, LargePhotosAreReducedOnceToWhatTrainingNeeds) {
  const auto dir = test::temp_dir("photo_large");
  const auto path = (dir / "big.png").string();
  save_png(path, disc_photo(1200, 1000, 400.f, true));
  const auto photos = load_photos({path}, small_config(), {}, nullptr);
  ASSERT_EQ(photos.size(), 1u);
  EXPECT_EQ(photos[0].source_width, 1200);
  // Largest window: crop_min (0.6) of the frame at scale_max -> about 64 px of
  // the reduced photo.
  EXPECT_LT(photos[0].rgb.width, 200);
  const double window = 0.6 * (photos[0].box_x1 - photos[0].box_x0) * 1.1;
  EXPECT_NEAR(window, 64, 3);
  // The window is still reported in the file's pixels.
  const PhotoSample s = PhotoDataset(photos, small_config(), {}, fake_depth).composite(0);
  EXPECT_NEAR(s.window[2] * s.scale / s.crop, 800 * 1.1, 800 * 1.1 * 0.02);
}

TEST(PhotoDataset, DirectionLabelsNamePhotosByFileNameOrStem) {
  const auto dir = test::temp_dir("photo_directions");
  const auto paths = write_disc_photos(dir, 3, true);
  PhotoLoadOptions o;
  o.directions = {"front=photo0", "back=photo2.png"};
  const auto photos = load_photos(paths, small_config(), o, nullptr);
  EXPECT_EQ(photos[0].direction, "front");
  EXPECT_EQ(photos[1].direction, "");
  EXPECT_EQ(photos[2].direction, "back");
  const PhotoDataset data(photos, small_config(), {}, fake_depth);
  EXPECT_TRUE(data.has_directions());
  EXPECT_EQ(data.composite(5).direction, "back");
  for (const char* bad : {"sideways=photo0", "front=nothere.png", "front", "front="}) {
    o.directions = {bad};
    EXPECT_THROW(load_photos(paths, small_config(), o, nullptr), Error) << bad;
  }
  o.directions = {"front=photo1", "back=photo1"};
  EXPECT_THROW(load_photos(paths, small_config(), o, nullptr), Error);
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(PhotoDataset, BadPhotosAreErrorsOrSkippedWithAWarning) {
  const auto dir = test::temp_dir("photo_bad");
  const MethodConfig config = small_config();
  // A folder without images (other files are not images either).
  fs::create_directories(dir / "empty");
  std::ofstream(dir / "empty" / "notes.txt") << "hello\n";
  EXPECT_NE(error_of([&] { collect_photo_paths({(dir / "empty").string()}, nullptr); }).find("no PNG or JPEG images"),
            std::string::npos);
  EXPECT_NE(error_of([&] { collect_photo_paths({(dir / "missing").string()}, nullptr); }).find("no such file"),
            std::string::npos);
  // A folder lists its images by name and reports the other files.
  fs::create_directories(dir / "mixed");
  write_disc_photos(dir / "mixed", 2, true);
  std::ofstream(dir / "mixed" / "readme.txt") << "x\n";
  std::vector<std::string> notes;
  const auto listed = collect_photo_paths({(dir / "mixed").string()}, &notes);
  ASSERT_EQ(listed.size(), 2u);
  EXPECT_EQ(fs::path(listed[0]).filename(), "photo0.png");
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("readme.txt"), std::string::npos);

  // Unreadable and tiny images: errors naming the file.
  const auto garbage = (dir / "garbage.png").string();
  std::ofstream(garbage) << "not a png";
  EXPECT_NE(error_of([&] { load_photos({garbage}, config, {}, nullptr); }).find(garbage), std::string::npos);
  const auto tiny = (dir / "tiny.png").string();
  save_png(tiny, disc_photo(16, 16, 5.f, true));
  EXPECT_NE(error_of([&] { load_photos({tiny}, config, {}, nullptr); }).find("16x16 pixels is too small"),
            std::string::npos);
  // No alpha, no mask file, no saliency model: the error says what to give.
  const auto opaque = (dir / "opaque.png").string();
  save_png(opaque, disc_photo(96, 80, 20.f, false));
  EXPECT_NE(error_of([&] { load_photos({opaque}, config, {}, nullptr); }).find("--saliency-model"), std::string::npos);

  // Empty and whole-frame masks: skipped with a warning; an error when none is
  // left.
  PhotoLoadOptions empty_saliency, full_saliency;
  empty_saliency.saliency = [](const Image& rgb) { return Image(rgb.width, rgb.height, 1, 0.1f); };
  full_saliency.saliency = [](const Image& rgb) { return Image(rgb.width, rgb.height, 1, 0.9f); };
  const auto good = write_disc_photos(dir, 1, true)[0];
  std::vector<std::string> warnings;
  auto kept = load_photos({opaque, good}, config, empty_saliency, &warnings);
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_EQ(kept[0].path, good);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find(opaque + ": skipped, its object mask (saliency) is empty"), std::string::npos);
  warnings.clear();
  kept = load_photos({opaque, good}, config, full_saliency, &warnings);
  ASSERT_EQ(kept.size(), 1u);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("covers 100% of the frame"), std::string::npos) << warnings[0];
  EXPECT_NE(error_of([&] { load_photos({opaque}, config, full_saliency, nullptr); }).find("no usable photo"),
            std::string::npos);
  // An RGBA photo that is fully opaque has no mask in its alpha.
  const auto rgba = (dir / "rgba.png").string();
  Image opaque_rgba = disc_photo(96, 80, 20.f, true);
  for (int y = 0; y < 80; ++y)
    for (int x = 0; x < 96; ++x) opaque_rgba.at(x, y, 3) = 1.f;
  save_png(rgba, opaque_rgba);
  EXPECT_NE(error_of([&] { load_photos({rgba}, config, {}, nullptr); }).find("has no alpha mask"), std::string::npos);
  // Bad numbers.
  MethodConfig bad = config;
  bad.transfer.photo_scale_min = 0.f;
  EXPECT_THROW(load_photos({good}, bad, {}, nullptr), Error);
}

}  // namespace
}  // namespace texture
