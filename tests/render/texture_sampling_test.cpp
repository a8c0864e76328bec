#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "render/texture_sampling.h"

namespace texture {
namespace {

// 4 x 2, one channel, value 10 * row + column (row 0 at the top).
Image ramp() {
  Image t(4, 2, 1);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x) t.at(x, y) = 10.f * y + x;
  return t;
}

float sample1(const Image& t, float u, float v) {
  float out = -1.f;
  sample_texture(t, u, v, &out);
  return out;
}

// Expected values worked by hand from grid_sample(align_corners=False, padding 'border') with
// kaolin's grid (2u - 1, -(2v - 1)): texel x = u W - 0.5, y = (1 - v) H - 0.5, clamped.
TEST(SampleTexture, MatchesGridSampleByHand) {
  const Image t = ramp();
  EXPECT_NEAR(sample1(t, 0.5f, 0.5f), 6.5f, 1e-6f);   // x 1.5, y 0.5: mean of 1, 2, 11, 12
  EXPECT_NEAR(sample1(t, 0.6f, 0.4f), 8.9f, 1e-5f);   // x 1.9, y 0.7
  EXPECT_NEAR(sample1(t, 0.3f, 0.8f), 0.7f, 1e-6f);   // x 0.7, y -0.1 -> border row 0
  EXPECT_NEAR(sample1(t, 0.125f, 0.75f), 0.f, 1e-6f); // the centre of texel (0, 0)
  EXPECT_NEAR(sample1(t, 0.875f, 0.25f), 13.f, 1e-6f);  // the centre of texel (3, 1)
}

TEST(SampleTexture, BorderPaddingAndUvClamp) {
  const Image t = ramp();
  EXPECT_NEAR(sample1(t, 1.f, 0.f), 13.f, 1e-6f);     // x 3.5 -> 3, y 1.5 -> 1
  EXPECT_NEAR(sample1(t, 0.f, 1.f), 0.f, 1e-6f);      // x -0.5 -> 0, y -0.5 -> 0
  EXPECT_NEAR(sample1(t, 0.1f, 0.1f), 10.f, 1e-6f);   // x -0.1 -> 0, y 1.3 -> 1
  EXPECT_NEAR(sample1(t, 1.7f, -3.f), 13.f, 1e-6f);   // kaolin clamps uv to [0, 1] first
  EXPECT_NEAR(sample1(t, -2.f, 0.5f), 5.f, 1e-6f);    // x 0, y 0.5
  EXPECT_NEAR(sample1(t, NAN, 0.5f), 5.f, 1e-6f);     // non-finite reads as 0
  EXPECT_NEAR(sample1(t, 0.5f, INFINITY), sample1(t, 0.5f, 0.f), 1e-6f);
}

TEST(SampleTexture, AllChannels) {
  Image t(2, 2, 3);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 2; ++x)
      for (int c = 0; c < 3; ++c) t.at(x, y, c) = (c + 1) * (x + 2 * y);
  float out[3];
  sample_texture(t, 0.5f, 0.5f, out);  // mean of 0, 1, 2, 3 times (c + 1)
  EXPECT_NEAR(out[0], 1.5f, 1e-6f);
  EXPECT_NEAR(out[1], 3.f, 1e-6f);
  EXPECT_NEAR(out[2], 4.5f, 1e-6f);
}

RasterFrame tiny_frame() {
  RasterFrame f;
  f.width = 3;
  f.height = 1;
  f.face_id = {-1, 0, 0};
  f.mask = {0, 1, 1};
  f.uv = {0.f, 0.f, 0.5f, 0.5f, 0.f, 1.f};
  f.barycentric.assign(9, 0.f);
  f.depth = {0.f, 1.f, 1.f};
  f.view_depth = {0.f, 1.f, 1.f};
  f.normal_z = {0.f, 1.f, 1.f};
  return f;
}

TEST(RenderColor, SamplesObjectPixelsAndFillsBackground) {
  Image t(2, 2, 3);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 2; ++x) {
      t.at(x, y, 0) = 0.1f + 0.2f * x;
      t.at(x, y, 1) = 0.3f + 0.4f * y;
      t.at(x, y, 2) = 0.5f;
    }
  const float bg[3] = {0.9f, 0.8f, 0.7f};
  const Image out = render_color(tiny_frame(), t, bg);
  ASSERT_EQ(out.width, 3);
  ASSERT_EQ(out.channels, 3);
  EXPECT_FLOAT_EQ(out.at(0, 0, 0), 0.9f);
  EXPECT_FLOAT_EQ(out.at(0, 0, 2), 0.7f);
  EXPECT_NEAR(out.at(1, 0, 0), 0.2f, 1e-6f);  // centre: mean of 0.1 and 0.3
  EXPECT_NEAR(out.at(1, 0, 1), 0.5f, 1e-6f);
  EXPECT_NEAR(out.at(2, 0, 0), 0.1f, 1e-6f);  // uv (0, 1) = top-left texel
  EXPECT_NEAR(out.at(2, 0, 1), 0.3f, 1e-6f);
}

TEST(RenderTextureValues, AllChannelsUnclampedZeroBackground) {
  Image meta(2, 2, 2);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 2; ++x) {
      meta.at(x, y, 0) = 2.5f;
      meta.at(x, y, 1) = -1.f + x;
    }
  const Image out = render_texture_values(tiny_frame(), meta);
  ASSERT_EQ(out.channels, 2);
  EXPECT_EQ(out.at(0, 0, 0), 0.f);
  EXPECT_EQ(out.at(0, 0, 1), 0.f);
  EXPECT_NEAR(out.at(1, 0, 0), 2.5f, 1e-6f);
  EXPECT_NEAR(out.at(1, 0, 1), -0.5f, 1e-6f);
  EXPECT_NEAR(out.at(2, 0, 1), -1.f, 1e-6f);
}

TEST(RenderColor, RefusesFramesWithoutUvsAndGreyTextures) {
  RasterFrame f = tiny_frame();
  const float bg[3] = {0, 0, 0};
  EXPECT_THROW(render_color(f, Image(2, 2, 1), bg), Error);
  EXPECT_NO_THROW(render_texture_values(f, Image(2, 2, 1)));
  f.uv.clear();
  EXPECT_THROW(render_color(f, Image(2, 2, 3), bg), Error);
  EXPECT_THROW(render_texture_values(f, Image(2, 2, 3)), Error);
  EXPECT_THROW(render_color(tiny_frame(), Image(), bg), Error);
}

TEST(RequireSquarePowerOfTwo, AcceptsAtlasSizesOnly) {
  EXPECT_NO_THROW(require_square_power_of_two(Image(1024, 1024, 3), "atlas.png"));
  EXPECT_NO_THROW(require_square_power_of_two(Image(1, 1, 3), "atlas.png"));
  EXPECT_THROW(require_square_power_of_two(Image(512, 256, 3), "atlas.png"), Error);
  EXPECT_THROW(require_square_power_of_two(Image(300, 300, 3), "atlas.png"), Error);
  EXPECT_THROW(require_square_power_of_two(Image(), "atlas.png"), Error);
  try {
    require_square_power_of_two(Image(300, 300, 3), "atlas.png");
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("atlas.png: ", 0), 0u);
  }
}

}  // namespace
}  // namespace texture
