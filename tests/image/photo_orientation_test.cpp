// image/photo_orientation: a JPEG written by stb with an EXIF APP1 segment injected, as phones
// write it (pixels as the sensor saw them, Orientation saying how to turn them), comes out as
// displayed.
#include "image/photo_orientation.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

#include "image/exif_test_files.h"
#include "image/image_io.h"
#include "support/test_support.h"

namespace texture {
namespace {
namespace fs = std::filesystem;

// 64x32 stored pixels: left half red, right half blue, a green 16x16 block in the top-left
// corner (solid blocks survive JPEG's loss).
Image stored_photo() {
  Image im(64, 32, 3);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 64; ++x) {
      const bool green = x < 16 && y < 16, left = x < 32;
      im.at(x, y, 0) = !green && left ? 1.f : 0.f;
      im.at(x, y, 1) = green ? 1.f : 0.f;
      im.at(x, y, 2) = !green && !left ? 1.f : 0.f;
    }
  return im;
}

// The colour (0 red, 1 green, 2 blue) of the 4x4 block centred at (x, y).
int colour_at(const Image& im, int x, int y) {
  float sum[3] = {0, 0, 0};
  for (int dy = -2; dy < 2; ++dy)
    for (int dx = -2; dx < 2; ++dx)
      for (int c = 0; c < 3; ++c) sum[c] += im.at(x + dx, y + dy, c);
  int best = 0;
  for (int c = 1; c < 3; ++c)
    if (sum[c] > sum[best]) best = c;
  return best;
}

constexpr int kRed = 0, kGreen = 1, kBlue = 2;

Image load_with(int orientation, const std::string& tag) {
  const fs::path path = test::temp_dir("photo_orientation") / (tag + ".jpg");
  const auto bytes = test::with_exif_orientation(test::jpeg_bytes(stored_photo()), orientation);
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  EXPECT_EQ(exif_orientation(bytes.data(), bytes.size()), orientation);
  return load_photo(path.string());
}

TEST(PhotoOrientation, Orientation6IsTurnedClockwise) {
  const Image im = load_with(6, "six");
  ASSERT_EQ(im.width, 32);  // stored 64x32, displayed portrait
  ASSERT_EQ(im.height, 64);
  // Turned clockwise: the stored top-left corner (green) is at the top right, the stored left
  // half (red) at the top, the right half (blue) at the bottom.
  EXPECT_EQ(colour_at(im, 24, 8), kGreen);
  EXPECT_EQ(colour_at(im, 8, 8), kRed);
  EXPECT_EQ(colour_at(im, 8, 24), kRed);
  EXPECT_EQ(colour_at(im, 8, 56), kBlue);
  EXPECT_EQ(colour_at(im, 24, 56), kBlue);
}

TEST(PhotoOrientation, Orientations8And3) {
  const Image ccw = load_with(8, "eight");
  ASSERT_EQ(ccw.width, 32);
  ASSERT_EQ(ccw.height, 64);
  EXPECT_EQ(colour_at(ccw, 8, 56), kGreen);  // the stored top-left corner at the bottom left
  EXPECT_EQ(colour_at(ccw, 24, 40), kRed);   // the stored left half at the bottom
  EXPECT_EQ(colour_at(ccw, 16, 8), kBlue);
  const Image turned = load_with(3, "three");
  ASSERT_EQ(turned.width, 64);
  ASSERT_EQ(turned.height, 32);
  EXPECT_EQ(colour_at(turned, 56, 24), kGreen);  // top-left corner at the bottom right
  EXPECT_EQ(colour_at(turned, 40, 8), kRed);     // the left half on the right
  EXPECT_EQ(colour_at(turned, 8, 8), kBlue);
}

TEST(PhotoOrientation, NoExifOrAPngIsAsStored) {
  const auto jpeg = test::jpeg_bytes(stored_photo());
  EXPECT_EQ(exif_orientation(jpeg.data(), jpeg.size()), 1);
  const auto png = encode_png(stored_photo());
  EXPECT_EQ(exif_orientation(png.data(), png.size()), 1);
  const Image plain = load_with(1, "one");
  EXPECT_EQ(plain.width, 64);
  EXPECT_EQ(colour_at(plain, 8, 8), kGreen);
}

TEST(PhotoOrientation, MirrorsAndTransposes) {
  Image im(3, 2, 1);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 3; ++x) im.at(x, y) = static_cast<float>(10 * y + x);  // 0 1 2 / 10 11 12
  EXPECT_EQ(apply_exif_orientation(im, 2).data, (std::vector<float>{2, 1, 0, 12, 11, 10}));
  EXPECT_EQ(apply_exif_orientation(im, 4).data, (std::vector<float>{10, 11, 12, 0, 1, 2}));
  EXPECT_EQ(apply_exif_orientation(im, 5).data, (std::vector<float>{0, 10, 1, 11, 2, 12}));
  EXPECT_EQ(apply_exif_orientation(im, 7).data, (std::vector<float>{12, 2, 11, 1, 10, 0}));
  EXPECT_EQ(apply_exif_orientation(im, 6).data, (std::vector<float>{10, 0, 11, 1, 12, 2}));
  EXPECT_EQ(apply_exif_orientation(im, 8).data, (std::vector<float>{2, 12, 1, 11, 0, 10}));
}

}  // namespace
}  // namespace texture
