#include "render/texture_sampling.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/error.h"
#include "render/parallel.h"

namespace texture {
namespace {

constexpr int kRowsPerTask = 32;

float clamp01(float v) { return std::isfinite(v) ? std::min(1.f, std::max(0.f, v)) : 0.f; }

}  // namespace

void sample_texture(const Image& texture, float u, float v, float* out) {
  const int w = texture.width, h = texture.height, c = texture.channels;
  if (w < 1 || h < 1 || c < 1 || texture.data.size() != static_cast<std::size_t>(w) * h * c) {
    for (int k = 0; k < c; ++k) out[k] = 0.f;
    return;
  }
  // kaolin: uv clamped to [0, 1], grid = (2u - 1, 1 - 2v); grid_sample(align_corners=False)
  // unnormalises to ((g + 1) size - 1) / 2, and 'border' clamps that index to [0, size - 1].
  const float gx = clamp01(u) * 2.f - 1.f;
  const float gy = -(clamp01(v) * 2.f - 1.f);
  const float ix = std::min(static_cast<float>(w - 1), std::max(0.f, ((gx + 1.f) * w - 1.f) * 0.5f));
  const float iy = std::min(static_cast<float>(h - 1), std::max(0.f, ((gy + 1.f) * h - 1.f) * 0.5f));
  const int x0 = static_cast<int>(std::floor(ix)), y0 = static_cast<int>(std::floor(iy));
  const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
  const float fx = ix - x0, fy = iy - y0;
  const float w00 = (1.f - fx) * (1.f - fy), w10 = fx * (1.f - fy), w01 = (1.f - fx) * fy, w11 = fx * fy;
  const float* p00 = &texture.data[texture.index(x0, y0)];
  const float* p10 = &texture.data[texture.index(x1, y0)];
  const float* p01 = &texture.data[texture.index(x0, y1)];
  const float* p11 = &texture.data[texture.index(x1, y1)];
  for (int k = 0; k < c; ++k) out[k] = w00 * p00[k] + w10 * p10[k] + w01 * p01[k] + w11 * p11[k];
}

namespace {

void check_frame(const RasterFrame& frame) {
  const std::size_t n = frame.pixels();
  if (frame.width < 1 || frame.height < 1 || frame.mask.size() != n)
    fail("render: the raster frame is empty or inconsistent");
  if (frame.uv.size() != 2 * n) fail("render: the mesh has no UVs (unwrap it first)");
}

void check_texture(const Image& texture) {
  if (texture.width < 1 || texture.height < 1 || texture.channels < 1 ||
      texture.data.size() != static_cast<std::size_t>(texture.width) * texture.height * texture.channels)
    fail("render: the texture is empty or inconsistent");
}

}  // namespace

Image render_color(const RasterFrame& frame, const Image& texture, const float background[3]) {
  check_frame(frame);
  check_texture(texture);
  if (texture.channels < 3)
    fail("render: the texture needs 3 colour channels, it has " + std::to_string(texture.channels));
  Image out(frame.width, frame.height, 3);
  const int tasks = (frame.height + kRowsPerTask - 1) / kRowsPerTask;
  render_detail::parallel_for(tasks, 0, [&](int t) {
    std::vector<float> value(texture.channels);
    const int y_end = std::min(frame.height, (t + 1) * kRowsPerTask);
    for (int y = t * kRowsPerTask; y < y_end; ++y)
      for (int x = 0; x < frame.width; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * frame.width + x;
        float* o = &out.data[3 * i];
        if (frame.mask[i]) {
          sample_texture(texture, frame.uv[2 * i], frame.uv[2 * i + 1], value.data());
          o[0] = value[0];
          o[1] = value[1];
          o[2] = value[2];
        } else {
          o[0] = background[0];
          o[1] = background[1];
          o[2] = background[2];
        }
      }
  });
  return out;
}

Image render_texture_values(const RasterFrame& frame, const Image& texture) {
  check_frame(frame);
  check_texture(texture);
  const int c = texture.channels;
  Image out(frame.width, frame.height, c, 0.f);
  const int tasks = (frame.height + kRowsPerTask - 1) / kRowsPerTask;
  render_detail::parallel_for(tasks, 0, [&](int t) {
    const int y_end = std::min(frame.height, (t + 1) * kRowsPerTask);
    for (int y = t * kRowsPerTask; y < y_end; ++y)
      for (int x = 0; x < frame.width; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * frame.width + x;
        if (frame.mask[i]) sample_texture(texture, frame.uv[2 * i], frame.uv[2 * i + 1], &out.data[c * i]);
      }
  });
  return out;
}

void require_square_power_of_two(const Image& texture, const std::string& what) {
  const int w = texture.width, h = texture.height;
  if (w < 1 || h < 1) fail(what + ": the texture is empty");
  if (w != h) fail(what + ": the texture must be square, it is " + std::to_string(w) + "x" + std::to_string(h));
  if ((w & (w - 1)) != 0) fail(what + ": the texture side must be a power of two, it is " + std::to_string(w));
}

Image frame_channel_image(const RasterFrame& frame, FrameChannel channel) {
  Image out(frame.width, frame.height, 1);
  for (std::size_t i = 0; i < frame.pixels(); ++i) {
    switch (channel) {
      case FrameChannel::depth: out.data[i] = frame.depth[i]; break;
      case FrameChannel::normal: out.data[i] = frame.mask[i] ? std::clamp(frame.normal_z[i], 0.f, 1.f) : 0.f; break;
      case FrameChannel::mask: out.data[i] = frame.mask[i] ? 1.f : 0.f; break;
    }
  }
  return out;
}

Image render_vertex_colors(const RasterFrame& frame, const Mesh& mesh, const Image& colors, const Image* background,
                           bool clamp, const std::vector<std::uint8_t>* painted,
                           const std::array<float, 3>& unpainted_color) {
  if (static_cast<std::size_t>(colors.width) * colors.height < mesh.positions.size())
    fail("vertex colours: " + std::to_string(static_cast<std::size_t>(colors.width) * colors.height) +
         " colours for a mesh of " + std::to_string(mesh.positions.size()) + " vertices");
  const int channels = colors.channels;
  Image out(frame.width, frame.height, channels, 0.f);
  for (std::size_t i = 0; i < frame.pixels(); ++i) {
    float* o = &out.data[i * channels];
    const std::int32_t f = frame.face_id[i];
    if (f < 0 || !frame.mask[i]) {
      if (background)
        for (int c = 0; c < channels; ++c) o[c] = background->data[i * background->channels + c];
      continue;
    }
    const Eigen::Vector3i& face = mesh.faces[static_cast<std::size_t>(f)];
    float weight[3];
    float total = 0.f;
    for (int k = 0; k < 3; ++k) {
      weight[k] = frame.barycentric[3 * i + k];
      if (painted && !(*painted)[static_cast<std::size_t>(face[k])]) weight[k] = 0.f;
      total += weight[k];
    }
    if (painted) {
      if (total < 0.5f) {
        for (int c = 0; c < channels; ++c) o[c] = unpainted_color[c % 3];
        continue;
      }
      for (float& w : weight) w /= total;
    }
    for (int c = 0; c < channels; ++c) {
      float v = 0.f;
      for (int k = 0; k < 3; ++k) v += weight[k] * colors.data[static_cast<std::size_t>(face[k]) * channels + c];
      o[c] = clamp ? std::clamp(v, 0.f, 1.f) : v;
    }
  }
  return out;
}

}  // namespace texture
