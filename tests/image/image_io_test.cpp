#include "image/image_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>

#include <stb_image_write.h>  // implementation compiled in image_io.cpp; used to make JPEGs

#include "core/error.h"
#include "core/file_util.h"
#include "support/test_support.h"

namespace texture {
namespace {

namespace fs = std::filesystem;

void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// A PNG signature and an IHDR chunk claiming w x h (stb checks dimensions before any data).
std::string png_header(std::uint32_t w, std::uint32_t h) {
  std::string s("\x89PNG\r\n\x1a\n", 8);
  auto be32 = [&](std::uint32_t v) {
    for (int k = 3; k >= 0; --k) s.push_back(static_cast<char>((v >> (8 * k)) & 0xFF));
  };
  be32(13);
  s += "IHDR";
  be32(w);
  be32(h);
  s += std::string("\x08\x02\x00\x00\x00", 5);
  be32(0);  // CRC (stb does not check it)
  return s;
}

TEST(ImageIo, PngRoundTripIsExactOnEightBitValues) {
  const auto dir = test::temp_dir("image_io_roundtrip");
  for (int channels = 1; channels <= 4; ++channels) {
    Image img(7, 5, channels);
    for (size_t i = 0; i < img.data.size(); ++i) img.data[i] = static_cast<float>((i * 37) % 256) / 255.f;
    const auto path = (dir / ("c" + std::to_string(channels) + ".png")).string();
    save_png(path, img);
    const Image back = load_image(path);
    ASSERT_EQ(back.width, 7);
    ASSERT_EQ(back.height, 5);
    ASSERT_EQ(back.channels, channels);
    for (size_t i = 0; i < img.data.size(); ++i) ASSERT_FLOAT_EQ(back.data[i], img.data[i]) << i;
  }
}

TEST(ImageIo, SaveClampsAndRounds) {
  const auto path = (test::temp_dir("image_io_clamp") / "c.png").string();
  Image img(5, 1, 1);
  img.data = {-0.5f, 2.f, std::numeric_limits<float>::quiet_NaN(), 100.4f / 255.f, 100.6f / 255.f};
  save_png(path, img);
  const Image back = load_image(path);
  EXPECT_FLOAT_EQ(back.data[0], 0.f);
  EXPECT_FLOAT_EQ(back.data[1], 1.f);
  EXPECT_FLOAT_EQ(back.data[2], 0.f);
  EXPECT_FLOAT_EQ(back.data[3], 100.f / 255.f);
  EXPECT_FLOAT_EQ(back.data[4], 101.f / 255.f);
}

TEST(ImageIo, RgbForcesThreeChannels) {
  const auto path = (test::temp_dir("image_io_rgb") / "g.png").string();
  Image grey(2, 2, 1);
  grey.data = {0.f, 0.2f, 0.4f, 1.f};
  save_png(path, grey);
  const Image rgb = load_image_rgb(path);
  ASSERT_EQ(rgb.channels, 3);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(rgb.at(1, 0, c), 0.2f, 0.5f / 255.f);

  Image rgba(1, 1, 4);
  rgba.data = {0.1f, 0.5f, 0.9f, 0.3f};
  save_png(path, rgba);
  const Image dropped = load_image_rgb(path);
  ASSERT_EQ(dropped.channels, 3);
  EXPECT_NEAR(dropped.at(0, 0, 2), 0.9f, 0.6f / 255.f);
}

TEST(ImageIo, ReadsJpeg) {
  const auto path = test::temp_dir("image_io_jpeg") / "flat.jpg";
  std::vector<unsigned char> pixels(16 * 16 * 3);
  for (size_t i = 0; i < pixels.size(); i += 3) pixels[i] = 200, pixels[i + 1] = 100, pixels[i + 2] = 50;
  std::string jpeg;
  auto append = [](void* ctx, void* data, int size) { static_cast<std::string*>(ctx)->append(static_cast<char*>(data), size); };
  ASSERT_TRUE(stbi_write_jpg_to_func(append, &jpeg, 16, 16, 3, pixels.data(), 95));
  write_bytes(path, jpeg);
  const Image img = load_image(path.string());
  ASSERT_EQ(img.width, 16);
  ASSERT_EQ(img.channels, 3);
  EXPECT_NEAR(img.at(8, 8, 0), 200.f / 255.f, 4.f / 255.f);  // lossy: a few levels
  EXPECT_NEAR(img.at(8, 8, 2), 50.f / 255.f, 4.f / 255.f);
}

TEST(ImageIo, BadFilesAreErrorsNamingTheFile) {
  const auto dir = test::temp_dir("image_io_bad");
  const auto empty = dir / "empty.png", garbage = dir / "garbage.png", huge = dir / "huge.png",
             zero = dir / "zero.png", truncated = dir / "truncated.png";
  write_bytes(empty, "");
  write_bytes(garbage, "this is not an image at all, just some text");
  write_bytes(huge, png_header(20000, 100));
  const auto absurd = dir / "absurd.png";  // so large that stb's own header check gives up
  write_bytes(absurd, png_header(100000, 100000));
  write_bytes(zero, png_header(0, 16));
  {
    Image img(32, 32, 3, 0.5f);
    save_png(truncated.string(), img);
    const auto bytes = read_file_bytes(truncated);
    write_bytes(truncated, std::string(bytes.begin(), bytes.begin() + bytes.size() / 2));
  }
  for (const auto& p : {empty, garbage, huge, zero, truncated, dir / "missing.png", dir}) {
    const std::string e = error_of([&] { load_image(p.string()); });
    EXPECT_NE(e.find(p.string()), std::string::npos) << p << ": " << e;
  }
  EXPECT_NE(error_of([&] { load_image(huge.string()); }).find("exceed"), std::string::npos);
  EXPECT_NE(error_of([&] { load_image(absurd.string()); }).find("exceed"), std::string::npos);
  EXPECT_NE(error_of([&] { load_image(empty.string()); }).find("empty"), std::string::npos);
}

TEST(ImageIo, FailedSaveKeepsTheOldFile) {
  const auto path = (test::temp_dir("image_io_atomic") / "keep.png").string();
  Image good(3, 3, 3, 0.25f);
  save_png(path, good);
  Image malformed;  // empty: cannot be encoded
  EXPECT_THROW(save_png(path, malformed), Error);
  const Image back = load_image(path);
  EXPECT_EQ(back.width, 3);
  EXPECT_NEAR(back.data[0], 0.25f, 0.5f / 255.f);
}

}  // namespace
}  // namespace texture
