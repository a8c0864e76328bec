#include "render/coverage.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace texture {
namespace {

// The R2 sequence (Roberts 2018): the plastic number's powers give a 2-D
// low-discrepancy set; points in the unit square fold into the triangle u + v
// <= 1.
Eigen::Vector2f r2_point(int k) {
  const double g = 1.32471795724474602596;
  const double a1 = 1.0 / g, a2 = 1.0 / (g * g);
  double u = std::fmod(0.5 + a1 * (k + 1), 1.0), v = std::fmod(0.5 + a2 * (k + 1), 1.0);
  if (u + v > 1.0) u = 1.0 - u, v = 1.0 - v;
  return {static_cast<float>(u), static_cast<float>(v)};
}

void set_bit(std::vector<std::uint64_t> &bits, std::size_t i) { bits[i >> 6] |= std::uint64_t{1} << (i & 63); }

}  // namespace

SurfaceSamples sample_surface(const Mesh &mesh, int target) {
  if (mesh.faces.empty()) fail("coverage: the mesh has no faces");
  const std::size_t nf = mesh.faces.size();
  std::vector<double> area(nf);
  SurfaceSamples s;
  s.face_normal.resize(nf);
  double total = 0;
  for (std::size_t f = 0; f < nf; ++f) {
    const auto &t = mesh.faces[f];
    const Eigen::Vector3f n =
        (mesh.positions[t[1]] - mesh.positions[t[0]]).cross(mesh.positions[t[2]] - mesh.positions[t[0]]);
    area[f] = 0.5 * n.norm();
    s.face_normal[f] = area[f] > 0 ? Eigen::Vector3f(n.normalized()) : Eigen::Vector3f::Zero();
    total += area[f];
  }
  if (!(total > 0)) fail("coverage: the mesh has no surface area");
  const bool uvs = mesh.has_uvs();
  for (std::size_t f = 0; f < nf; ++f) {
    const int n = std::max(1, static_cast<int>(std::lround(std::max(target, 1) * area[f] / total)));
    const auto &t = mesh.faces[f];
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector2f b = n == 1 ? Eigen::Vector2f(1.f / 3, 1.f / 3) : r2_point(k);
      const float w0 = 1.f - b.x() - b.y();
      s.position.push_back(w0 * mesh.positions[t[0]] + b.x() * mesh.positions[t[1]] + b.y() * mesh.positions[t[2]]);
      if (uvs) {
        const auto &u = mesh.uv_faces[f];
        s.uv.push_back(w0 * mesh.uvs[u[0]] + b.x() * mesh.uvs[u[1]] + b.y() * mesh.uvs[u[2]]);
      } else {
        s.uv.emplace_back(0.f, 0.f);
      }
      s.face.push_back(static_cast<std::int32_t>(f));
      s.weight.push_back(static_cast<float>(area[f] / total / n));
    }
  }
  return s;
}

SampleVisibility visible_samples(const SurfaceSamples &samples, const Camera &camera, const RasterFrame &frame,
                                 float grazing_cos, float face_on_cos) {
  if (frame.width != camera.width || frame.height != camera.height || frame.face_id.size() != frame.pixels() ||
      frame.view_depth.size() != frame.pixels() || frame.normal_z.size() != frame.pixels())
    fail("coverage: the frame does not belong to the camera");
  const std::size_t n = samples.size();
  SampleVisibility v;
  v.seen.assign((n + 63) / 64, 0);
  v.well.assign((n + 63) / 64, 0);
  v.face_on.assign((n + 63) / 64, 0);
  const Eigen::Vector3f right = camera.right(), up = camera.camera_up(), forward = camera.forward();
  const float thx = camera.tan_half_x(), thy = camera.tan_half_y();
  // World size of one pixel at unit depth: the depth bias grows with it and
  // with the slope.
  const float pixel_at_unit_depth = 2.f * thy / static_cast<float>(camera.height);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f d = samples.position[i] - camera.eye;
    const float depth = d.dot(forward);
    if (!(depth > 1e-6f)) continue;
    const float px = (d.dot(right) / (depth * thx) + 1.f) * 0.5f * camera.width;
    const float py = (1.f - d.dot(up) / (depth * thy)) * 0.5f * camera.height;
    if (!(px >= 0.f && py >= 0.f && px < camera.width && py < camera.height)) continue;
    const std::int32_t face = samples.face[i];
    const bool facing_eye = samples.face_normal[face].dot(-d) > 0.f;
    // The sample is seen through pixel `p` when p shows its face, or a face on
    // the same side of the same surface at the sample's depth (a neighbour: on
    // a dense mesh a sample's own face may cover no pixel centre). Same side:
    // both face the eye, or both face away (an open mesh seen from inside).
    // Depth: the covering face's slope-scaled bias, as shadow maps use, since
    // across a pixel its depth changes by about pixel size * tan(angle).
    auto seen_through = [&](std::size_t p) {
      const std::int32_t hit = frame.face_id[p];
      if (hit < 0) return false;
      if (hit == face) return true;
      const float cover = frame.normal_z[p];
      if (facing_eye != (cover > 0.f)) return false;
      const float c = std::max(std::fabs(cover), 0.05f);
      const float slope = std::sqrt(std::max(0.f, 1.f - c * c)) / c;
      return depth <= frame.view_depth[p] + pixel_at_unit_depth * depth * (1.f + slope);
    };
    // The four pixel centres around the sample: a sample within a pixel of the
    // silhouette or of its own (sub-pixel) face counts, as the projection's
    // bilinear taps reach it.
    const int x0 = std::max(0, static_cast<int>(std::floor(px - 0.5f)));
    const int y0 = std::max(0, static_cast<int>(std::floor(py - 0.5f)));
    const int x1 = std::min(camera.width - 1, x0 + 1), y1 = std::min(camera.height - 1, y0 + 1);
    const std::size_t w = static_cast<std::size_t>(frame.width);
    if (!seen_through(y0 * w + x0) && !seen_through(y0 * w + x1) && !seen_through(y1 * w + x0) &&
        !seen_through(y1 * w + x1))
      continue;
    const float cos = std::fabs(samples.face_normal[face].dot(forward));
    set_bit(v.seen, i);
    if (cos >= grazing_cos) set_bit(v.well, i);
    if (cos >= face_on_cos) set_bit(v.face_on, i);
  }
  return v;
}

SurfaceCoverage::SurfaceCoverage(const SurfaceSamples &samples, std::vector<float> region)
    : weight_(samples.weight), state_(samples.size(), unseen) {
  if (!region.empty() && region.size() != samples.size()) fail("coverage: the region does not match the samples");
  double sum = 0;
  for (std::size_t i = 0; i < weight_.size(); ++i) {
    if (!region.empty()) weight_[i] *= std::clamp(region[i], 0.f, 1.f);
    sum += weight_[i];
  }
  region_total_ = sum;
  for (auto &w : weight_) w = sum > 0 ? static_cast<float>(w / sum) : 0.f;
}

double SurfaceCoverage::add(const SampleVisibility &view) {
  double fresh = 0;
  for (std::size_t i = 0; i < state_.size(); ++i) {
    if (!view.test(view.seen, i)) continue;
    if (state_[i] == unseen) fresh += weight_[i];
    if (view.test(view.well, i))
      state_[i] = well_seen;
    else if (state_[i] == unseen)
      state_[i] = grazing;
  }
  return fresh;
}

double SurfaceCoverage::gain(const SampleVisibility &view, double grazing_weight, double face_on_weight) const {
  double g = 0;
  for (std::size_t word = 0; word < view.seen.size(); ++word) {
    std::uint64_t bits = view.seen[word];
    while (bits) {
      const int b = __builtin_ctzll(bits);
      bits &= bits - 1;
      const std::size_t i = (word << 6) + b;
      const bool well = (view.well[word] >> b) & 1u;
      if (state_[i] == unseen)
        g += weight_[i] * (well ? 1.0 : 1.0 - grazing_weight);
      else if (state_[i] == grazing && well)
        g += weight_[i] * grazing_weight;
      if (state_[i] != well_seen && ((view.face_on[word] >> b) & 1u)) g += weight_[i] * face_on_weight;
    }
  }
  return g;
}

double SurfaceCoverage::unseen_fraction() const {
  double u = 0;
  for (std::size_t i = 0; i < state_.size(); ++i) u += state_[i] == unseen ? weight_[i] : 0.f;
  return u;
}

double SurfaceCoverage::grazing_fraction() const {
  double g = 0;
  for (std::size_t i = 0; i < state_.size(); ++i) g += state_[i] == grazing ? weight_[i] : 0.f;
  return g;
}

}  // namespace texture
