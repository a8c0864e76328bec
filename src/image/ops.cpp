#include "image/ops.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.h"

namespace texture {
namespace {

void require_odd_kernel(int k, const char* what) {
  if (k < 1 || k % 2 == 0)
    fail(std::string(what) + ": kernel size must be odd and >= 1, got " + std::to_string(k));
}

void require_size(int width, int height, const char* what) {
  if (width < 1 || height < 1)
    fail(std::string(what) + ": output size must be positive, got " + std::to_string(width) + "x" +
         std::to_string(height));
}

void require_nonempty(int width, int height, const char* what) {
  if (width < 1 || height < 1) fail(std::string(what) + ": empty input image");
}

// One-dimensional pass of a binary morphology with a window of radius r, clipped to the image
// (the clipping is exactly cv2's morphology border: outside pixels are neutral). `dilating`:
// 1 when any pixel of the window is 1; otherwise (erosion) 1 when no pixel of the window is 0.
// Running counts make the cost independent of the kernel size.
void morph_rows(const Mask& in, Mask& out, int r, bool dilating) {
  const int w = in.width;
  const std::uint8_t wanted = dilating ? 1 : 0;  // the value whose presence decides
  for (int y = 0; y < in.height; ++y) {
    const std::uint8_t* src = in.data.data() + static_cast<std::size_t>(y) * w;
    std::uint8_t* dst = out.data.data() + static_cast<std::size_t>(y) * w;
    int count = 0;  // pixels == wanted in [x - r, x + r] clipped
    for (int x = 0; x < std::min(r, w); ++x) count += (src[x] != 0) == (wanted != 0);
    for (int x = 0; x < w; ++x) {
      const int enter = x + r;
      const int leave = x - r - 1;
      if (enter < w) count += (src[enter] != 0) == (wanted != 0);
      if (leave >= 0) count -= (src[leave] != 0) == (wanted != 0);
      dst[x] = dilating ? (count > 0) : (count == 0);
    }
  }
}

void morph_cols(const Mask& in, Mask& out, int r, bool dilating) {
  const int w = in.width, h = in.height;
  const bool wanted = dilating;
  std::vector<int> count(static_cast<std::size_t>(w), 0);
  auto add_row = [&](int y, int sign) {
    const std::uint8_t* src = in.data.data() + static_cast<std::size_t>(y) * w;
    for (int x = 0; x < w; ++x) count[x] += sign * ((src[x] != 0) == wanted);
  };
  for (int y = 0; y < std::min(r, h); ++y) add_row(y, +1);
  for (int y = 0; y < h; ++y) {
    if (y + r < h) add_row(y + r, +1);
    if (y - r - 1 >= 0) add_row(y - r - 1, -1);
    std::uint8_t* dst = out.data.data() + static_cast<std::size_t>(y) * w;
    for (int x = 0; x < w; ++x) dst[x] = dilating ? (count[x] > 0) : (count[x] == 0);
  }
}

// A square window is the product of a row and a column interval, and so is its clipped
// version, so both operations separate exactly into a row pass and a column pass.
Mask morphology(const Mask& mask, int k, bool dilating, const char* what) {
  require_odd_kernel(k, what);
  if (mask.size() != static_cast<std::size_t>(mask.width) * mask.height)
    fail(std::string(what) + ": mask data does not match its size");
  if (mask.empty() || k == 1) return mask;
  const int r = k / 2;
  Mask rows(mask.width, mask.height), out(mask.width, mask.height);
  morph_rows(mask, rows, r, dilating);
  morph_cols(rows, out, r, dilating);
  return out;
}

// torch's legacy nearest source index (UpSample.h nearest_idx).
std::vector<int> nearest_indices(int in, int out) {
  std::vector<int> idx(static_cast<std::size_t>(out));
  const float scale = static_cast<float>(in) / static_cast<float>(out);
  for (int i = 0; i < out; ++i) {
    if (out == in) {
      idx[i] = i;
    } else if (out == 2 * in) {
      idx[i] = i >> 1;
    } else {
      const float src = std::floor(static_cast<float>(i) * scale);
      idx[i] = std::min(static_cast<int>(src), in - 1);
    }
  }
  return idx;
}

// Taps of one output index along one axis: `n` source indices (already clamped) and weights.
struct AxisTaps {
  int n = 0;
  std::vector<int> index;     // out * n
  std::vector<float> weight;  // out * n
};

// area_pixel_compute_source_index for align_corners=False: scale * (dst + 0.5) - 0.5, the
// bracket evaluated in double as in torch's C++, the result stored in float; clamped at 0 for
// the linear mode only.
float source_index(float scale, int dst, bool cubic) {
  const float src = static_cast<float>(scale * (dst + 0.5) - 0.5);
  return (!cubic && src < 0.f) ? 0.f : src;
}

AxisTaps linear_taps(int in, int out) {
  AxisTaps t;
  t.n = 2;
  t.index.resize(static_cast<std::size_t>(out) * 2);
  t.weight.resize(static_cast<std::size_t>(out) * 2);
  const float scale = static_cast<float>(in) / static_cast<float>(out);
  for (int i = 0; i < out; ++i) {
    const float real = source_index(scale, i, false);
    const int i0 = static_cast<int>(real);
    const float l1 = std::min(std::max(real - static_cast<float>(i0), 0.f), 1.f);
    const float l0 = 1.f - l1;
    const int i1 = i0 + (i0 < in - 1 ? 1 : 0);
    t.index[2 * i] = std::min(i0, in - 1);
    t.index[2 * i + 1] = std::min(i1, in - 1);
    t.weight[2 * i] = l0;
    t.weight[2 * i + 1] = l1;
  }
  return t;
}

// Keys' cubic convolution kernel with a = -0.75 (torch's get_cubic_upsample_coefficients).
float cubic1(float x, float a) { return ((a + 2.f) * x - (a + 3.f)) * x * x + 1.f; }
float cubic2(float x, float a) { return ((a * x - 5.f * a) * x + 8.f * a) * x - 4.f * a; }

AxisTaps cubic_taps(int in, int out) {
  AxisTaps t;
  t.n = 4;
  t.index.resize(static_cast<std::size_t>(out) * 4);
  t.weight.resize(static_cast<std::size_t>(out) * 4);
  const float scale = static_cast<float>(in) / static_cast<float>(out);
  const float a = -0.75f;
  for (int i = 0; i < out; ++i) {
    const float real = source_index(scale, i, true);
    const float fl = std::floor(real);
    const int i0 = static_cast<int>(fl);
    const float x1 = real - fl;
    const float x2 = 1.f - x1;
    const float w[4] = {cubic2(x1 + 1.f, a), cubic1(x1, a), cubic1(x2, a), cubic2(x2 + 1.f, a)};
    for (int j = 0; j < 4; ++j) {
      t.index[4 * i + j] = std::max(std::min(i0 - 1 + j, in - 1), 0);
      t.weight[4 * i + j] = w[j];
    }
  }
  return t;
}

// out(y, x) = sum_k wy_k * (sum_l wx_l * in(y_k, x_l)), accumulated in that order, in float,
// as torch's generic upsampling kernel nests its dimensions (height outer).
Image resample(const Image& image, int width, int height, const AxisTaps& tx, const AxisTaps& ty) {
  Image out(width, height, image.channels);
  const int c = image.channels;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      for (int ch = 0; ch < c; ++ch) {
        float acc = 0.f;
        for (int k = 0; k < ty.n; ++k) {
          const int sy = ty.index[ty.n * y + k];
          float row = 0.f;
          for (int l = 0; l < tx.n; ++l) {
            const float v = image.data[image.index(tx.index[tx.n * x + l], sy, ch)] * tx.weight[tx.n * x + l];
            row = (l == 0) ? v : row + v;
          }
          const float v = row * ty.weight[ty.n * y + k];
          acc = (k == 0) ? v : acc + v;
        }
        out.data[out.index(x, y, ch)] = acc;
      }
    }
  }
  return out;
}

}  // namespace

Mask dilate(const Mask& mask, int k) { return morphology(mask, k, true, "dilate"); }
Mask erode(const Mask& mask, int k) { return morphology(mask, k, false, "erode"); }

Image resize_nearest(const Image& image, int width, int height) {
  require_nonempty(image.width, image.height, "resize_nearest");
  require_size(width, height, "resize_nearest");
  const auto ix = nearest_indices(image.width, width);
  const auto iy = nearest_indices(image.height, height);
  Image out(width, height, image.channels);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      for (int c = 0; c < image.channels; ++c) out.at(x, y, c) = image.at(ix[x], iy[y], c);
  return out;
}

Mask resize_nearest(const Mask& mask, int width, int height) {
  require_nonempty(mask.width, mask.height, "resize_nearest");
  require_size(width, height, "resize_nearest");
  const auto ix = nearest_indices(mask.width, width);
  const auto iy = nearest_indices(mask.height, height);
  Mask out(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) out.at(x, y) = mask.at(ix[x], iy[y]);
  return out;
}

Image resize_bilinear(const Image& image, int width, int height) {
  require_nonempty(image.width, image.height, "resize_bilinear");
  require_size(width, height, "resize_bilinear");
  return resample(image, width, height, linear_taps(image.width, width), linear_taps(image.height, height));
}

Image resize_bicubic(const Image& image, int width, int height) {
  require_nonempty(image.width, image.height, "resize_bicubic");
  require_size(width, height, "resize_bicubic");
  return resample(image, width, height, cubic_taps(image.width, width), cubic_taps(image.height, height));
}

Image gaussian_blur(const Image& image, int kernel_size, float sigma) {
  require_odd_kernel(kernel_size, "gaussian_blur");
  if (!(sigma > 0.f) || !std::isfinite(sigma)) fail("gaussian_blur: sigma must be positive and finite");
  // The reference's float32 weights (arange - (M-1)/2, exp(-n^2 / (2 std^2))). Its normalised
  // 2-D kernel is the outer product of the normalised 1-D kernel, so the blur separates; the
  // two passes accumulate in double (the reference's conv2d sums 441 float products in an
  // unspecified order, which is no more exact).
  const int r = kernel_size / 2;
  std::vector<double> w(static_cast<std::size_t>(kernel_size));
  double sum = 0;
  const float sig2 = 2.f * sigma * sigma;
  for (int i = 0; i < kernel_size; ++i) {
    const float n = static_cast<float>(i) - static_cast<float>(kernel_size - 1) / 2.f;
    w[i] = static_cast<double>(std::exp(-(n * n) / sig2));
    sum += w[i];
  }
  for (auto& v : w) v /= sum;
  const int W = image.width, H = image.height, C = image.channels;
  std::vector<double> rows(image.data.size(), 0.0);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      for (int c = 0; c < C; ++c) {
        double acc = 0;
        const int lo = std::max(0, x - r), hi = std::min(W - 1, x + r);
        for (int s = lo; s <= hi; ++s) acc += w[s - x + r] * image.data[image.index(s, y, c)];
        rows[image.index(x, y, c)] = acc;
      }
  Image out(W, H, C);
  for (int y = 0; y < H; ++y) {
    const int lo = std::max(0, y - r), hi = std::min(H - 1, y + r);
    for (int x = 0; x < W; ++x)
      for (int c = 0; c < C; ++c) {
        double acc = 0;
        for (int s = lo; s <= hi; ++s) acc += w[s - y + r] * rows[image.index(x, s, c)];
        out.data[out.index(x, y, c)] = static_cast<float>(acc);
      }
  }
  return out;
}

Image mask_to_image(const Mask& mask) {
  Image out(mask.width, mask.height, 1);
  for (std::size_t i = 0; i < mask.data.size(); ++i) out.data[i] = mask.data[i] ? 1.f : 0.f;
  return out;
}

Mask image_to_mask(const Image& image, int channel) {
  if (channel < 0 || channel >= image.channels) fail("image_to_mask: channel out of range");
  Mask out(image.width, image.height);
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) out.at(x, y) = image.at(x, y, channel) != 0.f;
  return out;
}

}  // namespace texture
