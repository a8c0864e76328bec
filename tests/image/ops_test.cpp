// image/ops: morphology against a brute-force evaluation of cv2's definition, resizing against
// values worked out by hand from torch's formulas, the blur against a direct 2-D convolution.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.h"
#include "image/ops.h"

namespace texture {
namespace {

Mask random_mask(int w, int h, double p, unsigned seed) {
  std::mt19937 rng(seed);
  std::bernoulli_distribution b(p);
  Mask m(w, h);
  for (auto& v : m.data) v = b(rng);
  return m;
}

// cv2.dilate / cv2.erode with a k x k box, BORDER_CONSTANT with the morphology default value:
// the window is simply clipped to the image.
Mask brute_force(const Mask& m, int k, bool dilating) {
  Mask out(m.width, m.height);
  const int r = k / 2;
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) {
      bool any = false, all = true;
      for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= m.width || yy >= m.height) continue;
          any = any || m.at(xx, yy);
          all = all && m.at(xx, yy);
        }
      out.at(x, y) = dilating ? any : all;
    }
  return out;
}

TEST(Morphology, MatchesBruteForceForEveryKernelAndDensity) {
  int checked = 0;
  for (int k : {1, 3, 5, 7, 19, 25, 31})
    for (double p : {0.02, 0.5, 0.97}) {
      const Mask m = random_mask(37, 29, p, static_cast<unsigned>(k * 100 + p * 10));
      EXPECT_EQ(dilate(m, k).data, brute_force(m, k, true).data) << "dilate k=" << k << " p=" << p;
      EXPECT_EQ(erode(m, k).data, brute_force(m, k, false).data) << "erode k=" << k << " p=" << p;
      ++checked;
    }
  EXPECT_EQ(checked, 21);
}

TEST(Morphology, BorderNeitherShrinksErosionNorGrowsDilation) {
  Mask full(12, 9, 1);
  EXPECT_EQ(erode(full, 7).count(), full.size());  // the outside never erodes
  Mask corner(12, 9, 0);
  corner.at(0, 0) = 1;
  const Mask d = dilate(corner, 5);
  EXPECT_EQ(d.count(), 9u);  // 3x3 inside the image, nothing wraps
  EXPECT_EQ(d.at(2, 2), 1);
  EXPECT_EQ(d.at(3, 0), 0);
}

TEST(Morphology, KernelLargerThanImage) {
  Mask m(4, 3, 0);
  m.at(1, 1) = 1;
  EXPECT_EQ(dilate(m, 31).count(), m.size());
  EXPECT_EQ(erode(m, 31).count(), 0u);
}

TEST(Morphology, RejectsEvenKernels) {
  Mask m(4, 4, 1);
  EXPECT_THROW(dilate(m, 4), Error);
  EXPECT_THROW(erode(m, 0), Error);
}

Image row_image(std::initializer_list<float> v) {
  Image img(static_cast<int>(v.size()), 1, 1);
  std::copy(v.begin(), v.end(), img.data.begin());
  return img;
}

TEST(ResizeNearest, LegacyTorchRule) {
  // 3 -> 5: floor(i * 0.6) = 0 0 1 1 2 (no half-pixel offset: not 'nearest-exact').
  const Image a = resize_nearest(row_image({10, 20, 30}), 5, 1);
  EXPECT_EQ(a.data, (std::vector<float>{10, 10, 20, 20, 30}));
  // 5 -> 3: floor(i * 5/3) = 0 1 3.
  const Image b = resize_nearest(row_image({0, 1, 2, 3, 4}), 3, 1);
  EXPECT_EQ(b.data, (std::vector<float>{0, 1, 3}));
  // Masks use the same rule; 2x is dst >> 1.
  Mask m(2, 1);
  m.data = {0, 1};
  EXPECT_EQ(resize_nearest(m, 4, 1).data, (std::vector<std::uint8_t>{0, 0, 1, 1}));
}

TEST(ResizeNearest, FloatScaleRoundingMatchesTorch) {
  // 100 -> 3: floor(i * float32(100 / 3)) = 0, 33, 66 (the last index is never clamped here).
  Image in(100, 1, 1);
  for (int i = 0; i < 100; ++i) in.data[i] = static_cast<float>(i);
  const Image out = resize_nearest(in, 3, 1);
  EXPECT_EQ(out.data, (std::vector<float>{0, 33, 66}));
}

TEST(ResizeBilinear, HalfPixelCentresClampedAtZero) {
  // 2 -> 4, align_corners=False: sources -0.25 (clamped to 0), 0.25, 0.75, 1.25 (last index).
  const Image out = resize_bilinear(row_image({0, 1}), 4, 1);
  EXPECT_FLOAT_EQ(out.data[0], 0.f);
  EXPECT_FLOAT_EQ(out.data[1], 0.25f);
  EXPECT_FLOAT_EQ(out.data[2], 0.75f);
  EXPECT_FLOAT_EQ(out.data[3], 1.f);
  Image c(7, 5, 3, 0.375f);
  for (float v : resize_bilinear(c, 3, 11).data) EXPECT_FLOAT_EQ(v, 0.375f);
}

TEST(ResizeBicubic, KeysKernelOvershootsWithClampedTaps) {
  // 2 -> 4: dst 0 reads source -0.25 = floor -1 with t = 0.75; taps -2..1 clamp to 0, 0, 0, 1,
  // so the value is the last weight, cubic2(1.25) with a = -0.75: -0.10546875.
  const Image out = resize_bicubic(row_image({0, 1}), 4, 1);
  EXPECT_NEAR(out.data[0], -0.10546875f, 1e-7f);
  EXPECT_NEAR(out.data[3], 1.10546875f, 1e-6f);  // mirror image
  Image c(9, 6, 1, 0.6f);
  for (float v : resize_bicubic(c, 4, 4).data) EXPECT_NEAR(v, 0.6f, 1e-6f);
}

TEST(ResizeBicubic, RejectsEmptyOutput) {
  Image c(3, 3, 1, 0.f);
  EXPECT_THROW(resize_bicubic(c, 0, 4), Error);
  EXPECT_THROW(resize_bilinear(Image(), 4, 4), Error);
}

TEST(GaussianBlur, MatchesDirectConvolutionWithZeroPadding) {
  const Mask m = random_mask(30, 23, 0.4, 7);
  const Image img = mask_to_image(m);
  const int k = 21;
  const double sigma = 16;
  const Image out = gaussian_blur(img, k, static_cast<float>(sigma));
  std::vector<double> g2(k * k);
  double sum = 0;
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) {
      const double a = i - 10, b = j - 10;
      g2[i * k + j] = std::exp(-(a * a + b * b) / (2 * sigma * sigma));
      sum += g2[i * k + j];
    }
  double max_diff = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      double acc = 0;
      for (int i = 0; i < k; ++i)
        for (int j = 0; j < k; ++j) {
          const int yy = y + i - 10, xx = x + j - 10;
          if (yy >= 0 && yy < img.height && xx >= 0 && xx < img.width) acc += g2[i * k + j] / sum * img.at(xx, yy);
        }
      max_diff = std::max(max_diff, std::fabs(acc - out.at(x, y)));
    }
  EXPECT_LT(max_diff, 1e-6);
  // Zero padding: a constant image darkens towards the corners.
  const Image ones = gaussian_blur(Image(40, 40, 1, 1.f), 21, 16.f);
  EXPECT_NEAR(ones.at(20, 20), 1.f, 1e-6f);
  EXPECT_LT(ones.at(0, 0), 0.35f);
}

}  // namespace
}  // namespace texture
