#include "render/rasterizer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include <Eigen/Geometry>

#include "core/error.h"
#include "render/parallel.h"

namespace texture {
namespace {

using render_detail::parallel_for;

constexpr int kSubpixelBits = 8;  // 1/256 pixel: exact, shared-edge-consistent coverage
constexpr float kSubpixel = static_cast<float>(1 << kSubpixelBits);
constexpr std::int64_t kHalfPixel = 1 << (kSubpixelBits - 1);
// Guard band in NDC units: triangles are clipped to |x|, |y| <= kGuard * depth * tan, which
// keeps fixed-point coordinates far from int64 overflow while leaving the visible image untouched.
constexpr float kGuard = 4.f;
constexpr float kNearDepth = 1e-5f;  // the eye is at depth 0; anything closer is clipped away
constexpr int kBandRows = 16;        // rows per work item
constexpr int kFacesPerSetupTask = 4096;

// A screen-space triangle ready for scan conversion (counter-clockwise in y-down pixel space
// after orientation fix-up, i.e. positive doubled area).
struct ScreenTriangle {
  std::int64_t x[3], y[3];  // fixed point
  float inv_depth[3];
  int face;
  int min_x, max_x, min_y, max_y;  // pixel bounding box, clamped to the image
};

struct FaceSetup {
  Eigen::Vector3f v0, e1, e2;  // camera-space corner 0 and edges, for barycentrics
  Eigen::Vector3f normal;      // (e1 x e2), not normalised
  float inv_nn = 0.f;          // 1 / |normal|^2, 0 for degenerate faces
  float normal_z = 0.f;        // unit normal's camera-space z
};

struct ClipVertex {
  Eigen::Vector3f p;  // camera space
};

// Signed distances of a camera-space point to the clip planes (inside when >= 0).
std::array<float, 5> plane_distances(const Eigen::Vector3f& p, float gx, float gy) {
  const float depth = -p.z();
  return {depth - kNearDepth, gx * depth - p.x(), gx * depth + p.x(), gy * depth - p.y(), gy * depth + p.y()};
}

// Sutherland-Hodgman against the five planes. Returns the clipped convex polygon.
int clip_polygon(const Eigen::Vector3f in[3], float gx, float gy, Eigen::Vector3f out[16]) {
  Eigen::Vector3f a[16], b[16];
  int n = 3;
  for (int i = 0; i < 3; ++i) a[i] = in[i];
  for (int plane = 0; plane < 5 && n > 0; ++plane) {
    int m = 0;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3f& p = a[i];
      const Eigen::Vector3f& q = a[(i + 1) % n];
      const float dp = plane_distances(p, gx, gy)[plane];
      const float dq = plane_distances(q, gx, gy)[plane];
      if (dp >= 0.f) b[m++] = p;
      if ((dp >= 0.f) != (dq >= 0.f)) {
        const float t = dp / (dp - dq);
        b[m++] = p + t * (q - p);
      }
      if (m >= 15) break;  // a triangle clipped by 5 planes has at most 8 vertices
    }
    n = m;
    for (int i = 0; i < n; ++i) a[i] = b[i];
  }
  for (int i = 0; i < n; ++i) out[i] = a[i];
  return n;
}

// Per-call working memory (projected vertices, face set-up, screen triangles, band lists),
// kept per calling thread so that successive views reuse it instead of faulting in ~20 MB of
// fresh pages each time (on the VMs this project runs on, page faults dominate otherwise).
struct Scratch {
  std::vector<Eigen::Vector3f> camera_positions;
  std::vector<FaceSetup> faces;
  std::vector<std::vector<ScreenTriangle>> chunks;  // one per set-up task, in face order
  std::vector<std::vector<const ScreenTriangle*>> band_triangles;
  std::vector<float> band_near, band_far;
};

Scratch& thread_scratch() {
  static thread_local Scratch scratch;
  return scratch;
}

class Rasterizer {
 public:
  Rasterizer(const Mesh& mesh, const Camera& camera, const RasterOptions& options)
      : mesh_(mesh),
        camera_(camera),
        options_(options),
        width_(camera.width),
        height_(camera.height),
        scratch_(thread_scratch()),
        camera_positions_(scratch_.camera_positions),
        faces_(scratch_.faces),
        chunks_(scratch_.chunks),
        band_triangles_(scratch_.band_triangles),
        band_near_(scratch_.band_near),
        band_far_(scratch_.band_far) {}

  void run(RasterFrame& frame) {
    validate();
    setup_faces();
    bin_triangles();
    prepare_frame(frame);
    scan_convert(frame);
    resolve_attributes(frame);
    normalize_depth(frame);
  }

 private:
  void validate() const {
    if (width_ < 1 || height_ < 1) fail("render: the image size must be positive");
    if (static_cast<long long>(width_) * height_ > (1ll << 28)) fail("render: the image is too large");
    if (!camera_.eye.allFinite() || !camera_.target.allFinite() || !camera_.up.allFinite() ||
        !std::isfinite(camera_.fov_deg) || !(camera_.fov_deg > 0.f && camera_.fov_deg < 180.f))
      fail("render: invalid camera");
    const int nv = static_cast<int>(mesh_.positions.size());
    for (const auto& p : mesh_.positions)
      if (!p.allFinite()) fail("render: the mesh has a non-finite vertex");
    for (const auto& f : mesh_.faces)
      for (int k = 0; k < 3; ++k)
        if (f[k] < 0 || f[k] >= nv) fail("render: a face index is out of range");
    if (mesh_.has_uvs()) {
      const int nt = static_cast<int>(mesh_.uvs.size());
      for (const auto& f : mesh_.uv_faces)
        for (int k = 0; k < 3; ++k)
          if (f[k] < 0 || f[k] >= nt) fail("render: a UV index is out of range");
    }
  }

  void setup_faces() {
    const Eigen::Matrix4f view = camera_.view_matrix();
    const Eigen::Matrix3f rot = view.block<3, 3>(0, 0);
    const Eigen::Vector3f trans = view.block<3, 1>(0, 3);
    camera_positions_.resize(mesh_.positions.size());
    const int nv = static_cast<int>(mesh_.positions.size());
    const int vertex_tasks = (nv + 65535) / 65536;
    parallel_for(vertex_tasks, options_.threads, [&](int t) {
      const int end = std::min(nv, (t + 1) * 65536);
      for (int i = t * 65536; i < end; ++i) camera_positions_[i] = rot * mesh_.positions[i] + trans;
    });

    tx_ = camera_.tan_half_x();
    ty_ = camera_.tan_half_y();
    const int nf = static_cast<int>(mesh_.faces.size());
    faces_.resize(nf);
    const int tasks = (nf + kFacesPerSetupTask - 1) / kFacesPerSetupTask;
    if (static_cast<int>(chunks_.size()) < tasks) chunks_.resize(tasks);
    chunks_tasks_ = tasks;
    parallel_for(tasks, options_.threads, [&](int t) {
      chunks_[t].clear();
      const int end = std::min(nf, (t + 1) * kFacesPerSetupTask);
      for (int f = t * kFacesPerSetupTask; f < end; ++f) setup_face(f, chunks_[t]);
    });
  }

  void setup_face(int f, std::vector<ScreenTriangle>& out) {
    const Eigen::Vector3i& idx = mesh_.faces[f];
    const Eigen::Vector3f c[3] = {camera_positions_[idx[0]], camera_positions_[idx[1]], camera_positions_[idx[2]]};
    FaceSetup& s = faces_[f];
    s.v0 = c[0];
    s.e1 = c[1] - c[0];
    s.e2 = c[2] - c[0];
    s.normal = s.e1.cross(s.e2);
    const float nn = s.normal.squaredNorm();
    s.inv_nn = nn > 0.f && std::isfinite(nn) ? 1.f / nn : 0.f;
    s.normal_z = nn > 0.f && std::isfinite(nn) ? s.normal.z() / std::sqrt(nn) : 0.f;
    if (s.inv_nn == 0.f) return;  // degenerate: covers no pixel
    if (options_.cull_back_faces && s.normal.dot(c[0]) >= 0.f) return;  // faces away from the eye

    const float gx = kGuard * tx_, gy = kGuard * ty_;
    bool all_inside = true;
    for (int plane = 0; plane < 5; ++plane) {
      int outside = 0;
      for (int k = 0; k < 3; ++k) outside += plane_distances(c[k], gx, gy)[plane] < 0.f;
      if (outside == 3) return;  // entirely beyond one plane
      all_inside = all_inside && outside == 0;
    }
    if (all_inside) {
      emit(f, c[0], c[1], c[2], out);
      return;
    }
    Eigen::Vector3f poly[16];
    const int n = clip_polygon(c, gx, gy, poly);
    for (int i = 1; i + 1 < n; ++i) emit(f, poly[0], poly[i], poly[i + 1], out);
  }

  void emit(int face, const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
            std::vector<ScreenTriangle>& out) const {
    const Eigen::Vector3f* v[3] = {&a, &b, &c};
    ScreenTriangle t;
    t.face = face;
    for (int k = 0; k < 3; ++k) {
      const float depth = -v[k]->z();
      const float px = (v[k]->x() / (depth * tx_) + 1.f) * 0.5f * width_;
      const float py = (1.f - v[k]->y() / (depth * ty_)) * 0.5f * height_;
      t.x[k] = std::llround(static_cast<double>(px) * kSubpixel);
      t.y[k] = std::llround(static_cast<double>(py) * kSubpixel);
      t.inv_depth[k] = 1.f / depth;
    }
    const std::int64_t area =
        (t.x[1] - t.x[0]) * (t.y[2] - t.y[0]) - (t.y[1] - t.y[0]) * (t.x[2] - t.x[0]);
    if (area == 0) return;
    if (area < 0) {  // make the doubled area positive; corner order is irrelevant here
      std::swap(t.x[1], t.x[2]);
      std::swap(t.y[1], t.y[2]);
      std::swap(t.inv_depth[1], t.inv_depth[2]);
    }
    const std::int64_t min_fx = std::min({t.x[0], t.x[1], t.x[2]}), max_fx = std::max({t.x[0], t.x[1], t.x[2]});
    const std::int64_t min_fy = std::min({t.y[0], t.y[1], t.y[2]}), max_fy = std::max({t.y[0], t.y[1], t.y[2]});
    // Pixel j's centre is j * 256 + 128: the first centre >= min and the last <= max.
    auto first_center = [](std::int64_t v) {
      const std::int64_t s = v - kHalfPixel;
      return s <= 0 ? -((-s) >> kSubpixelBits) : ((s + (1 << kSubpixelBits) - 1) >> kSubpixelBits);
    };
    auto last_center = [](std::int64_t v) {
      const std::int64_t s = v - kHalfPixel;
      return s >= 0 ? (s >> kSubpixelBits) : -(((-s) + (1 << kSubpixelBits) - 1) >> kSubpixelBits);
    };
    t.min_x = static_cast<int>(std::max<std::int64_t>(0, first_center(min_fx)));
    t.max_x = static_cast<int>(std::min<std::int64_t>(width_ - 1, last_center(max_fx)));
    t.min_y = static_cast<int>(std::max<std::int64_t>(0, first_center(min_fy)));
    t.max_y = static_cast<int>(std::min<std::int64_t>(height_ - 1, last_center(max_fy)));
    if (t.min_x > t.max_x || t.min_y > t.max_y) return;
    out.push_back(t);
  }

  void bin_triangles() {
    bands_ = (height_ + kBandRows - 1) / kBandRows;
    if (static_cast<int>(band_triangles_.size()) < bands_) band_triangles_.resize(bands_);
    for (int b = 0; b < bands_; ++b) band_triangles_[b].clear();
    // Chunks are contiguous face ranges taken in order, so every band lists its triangles
    // sorted by face id: depth ties resolve to the lowest face id whatever the threading.
    for (int c = 0; c < chunks_tasks_; ++c)
      for (const ScreenTriangle& t : chunks_[c])
        for (int b = t.min_y / kBandRows; b <= t.max_y / kBandRows; ++b) band_triangles_[b].push_back(&t);
  }

  // Sizes the buffers without clearing them: pass 1 initialises the z-buffer band by band and
  // pass 2 writes every field of every pixel. Reusing a frame of the same size therefore costs
  // no allocation -- first-touch page faults of ~50 MB per 1200x1200 frame are otherwise the
  // largest cost of a view on a virtual machine (see docs/RENDERING.md).
  void prepare_frame(RasterFrame& frame) const {
    frame.width = width_;
    frame.height = height_;
    const std::size_t n = frame.pixels();
    frame.face_id.resize(n);
    frame.barycentric.resize(3 * n);
    if (mesh_.has_uvs())
      frame.uv.resize(2 * n);
    else
      frame.uv.clear();
    frame.depth.resize(n);
    frame.view_depth.resize(n);
    frame.normal_z.resize(n);
    frame.mask.resize(n);
  }

  // Pass 1: coverage and the z-buffer, kept in frame.view_depth as 1/depth (larger = nearer;
  // ties keep the lower face id) until pass 2 turns it into the depth.
  void scan_convert(RasterFrame& frame) {
    parallel_for(bands_, options_.threads, [&](int band) {
      const int y_begin = band * kBandRows, y_end = std::min(height_, y_begin + kBandRows) - 1;
      const std::size_t first = static_cast<std::size_t>(y_begin) * width_;
      const std::size_t last = static_cast<std::size_t>(y_end + 1) * width_;
      std::fill(frame.face_id.begin() + first, frame.face_id.begin() + last, -1);
      std::fill(frame.view_depth.begin() + first, frame.view_depth.begin() + last, 0.f);
      for (const ScreenTriangle* t : band_triangles_[band]) draw(*t, y_begin, y_end, frame);
    });
  }

  void draw(const ScreenTriangle& t, int y_begin, int y_end, RasterFrame& frame) {
    // Edge i is opposite corner i: E_i(p) = (b - a) x (p - a) with (a, b) = corners (i+1, i+2).
    std::int64_t ax[3], ay[3], bias[3];
    for (int i = 0; i < 3; ++i) {
      const int a = (i + 1) % 3, b = (i + 2) % 3;
      ax[i] = -(t.y[b] - t.y[a]);  // dE/dx
      ay[i] = t.x[b] - t.x[a];     // dE/dy
      // Top-left rule: a pixel centre exactly on the edge belongs to this triangle only when
      // the interior lies to the right of the edge (left edge) or below a horizontal edge
      // (top edge, y down); the neighbour across the edge sees the opposite normal.
      const bool top_left = ax[i] > 0 || (ax[i] == 0 && ay[i] > 0);
      bias[i] = top_left ? 0 : -1;
    }
    const double inv_area = 1.0 / static_cast<double>((t.x[1] - t.x[0]) * (t.y[2] - t.y[0]) -
                                                      (t.y[1] - t.y[0]) * (t.x[2] - t.x[0]));
    const int y0 = std::max(t.min_y, y_begin), y1 = std::min(t.max_y, y_end);
    const std::int64_t step = std::int64_t(1) << kSubpixelBits;
    // 1/depth is affine in screen space: its step per pixel along x.
    const double dz = static_cast<double>(step) * inv_area *
                      (ax[0] * double(t.inv_depth[0]) + ax[1] * double(t.inv_depth[1]) + ax[2] * double(t.inv_depth[2]));
    for (int y = y0; y <= y1; ++y) {
      const std::int64_t py = (std::int64_t(y) << kSubpixelBits) + kHalfPixel;
      const std::int64_t px0 = (std::int64_t(t.min_x) << kSubpixelBits) + kHalfPixel;
      std::int64_t w[3];
      for (int i = 0; i < 3; ++i) {
        const int a = (i + 1) % 3;
        w[i] = ax[i] * (px0 - t.x[a]) + ay[i] * (py - t.y[a]);
      }
      const std::size_t row = static_cast<std::size_t>(y) * width_;
      double z = (static_cast<double>(w[0]) * t.inv_depth[0] + static_cast<double>(w[1]) * t.inv_depth[1] +
                  static_cast<double>(w[2]) * t.inv_depth[2]) * inv_area;
      for (int x = t.min_x; x <= t.max_x; ++x, z += dz) {
        if (((w[0] + bias[0]) | (w[1] + bias[1]) | (w[2] + bias[2])) >= 0) {
          const float inv_depth = static_cast<float>(z);
          const std::size_t i = row + x;
          float& best = frame.view_depth[i];
          if (inv_depth > best || (inv_depth == best && frame.face_id[i] > t.face)) {
            best = inv_depth;
            frame.face_id[i] = t.face;
          }
        }
        for (int i = 0; i < 3; ++i) w[i] += ax[i] * step;
      }
    }
  }

  // Pass 2: per covered pixel, the point of the winning face on the pixel's ray, its
  // barycentrics in 3-D (perspective-correct by construction), UV, depth and normal.
  void resolve_attributes(RasterFrame& frame) {
    const bool uvs = mesh_.has_uvs();
    band_near_.assign(bands_, std::numeric_limits<float>::infinity());
    band_far_.assign(bands_, 0.f);
    parallel_for(bands_, options_.threads, [&](int band) {
      const int y_begin = band * kBandRows, y_end = std::min(height_, y_begin + kBandRows);
      float near = std::numeric_limits<float>::infinity(), far = 0.f;
      for (int y = y_begin; y < y_end; ++y) {
        const float yn = 1.f - 2.f * (y + 0.5f) / height_;
        for (int x = 0; x < width_; ++x) {
          const std::size_t i = static_cast<std::size_t>(y) * width_ + x;
          const int f = frame.face_id[i];
          const float inv_depth = frame.view_depth[i];
          if (f < 0 || !(inv_depth > 0.f)) {
            frame.face_id[i] = -1;
            frame.barycentric[3 * i] = frame.barycentric[3 * i + 1] = frame.barycentric[3 * i + 2] = 0.f;
            if (uvs) frame.uv[2 * i] = frame.uv[2 * i + 1] = 0.f;
            frame.depth[i] = frame.view_depth[i] = frame.normal_z[i] = 0.f;
            frame.mask[i] = 0;
            continue;
          }
          const FaceSetup& s = faces_[f];
          const float xn = 2.f * (x + 0.5f) / width_ - 1.f;
          // Depth from the exact ray / face-plane intersection: the z-buffer's 1/z comes from
          // vertices snapped to 1/256 pixel, which is only good for ordering. Faces seen almost
          // edge-on keep the z-buffer value.
          const Eigen::Vector3f ray(xn * tx_, yn * ty_, -1.f);
          const float denom = s.normal.dot(ray);
          float depth = s.normal.dot(s.v0) / denom;
          const float zbuffer_depth = 1.f / inv_depth;
          if (!(std::isfinite(depth) && depth > 0.f && std::abs(depth - zbuffer_depth) < 0.01f * zbuffer_depth))
            depth = zbuffer_depth;
          const Eigen::Vector3f p = ray * depth;
          const Eigen::Vector3f d = p - s.v0;
          float b1 = s.normal.dot(d.cross(s.e2)) * s.inv_nn;
          float b2 = s.normal.dot(s.e1.cross(d)) * s.inv_nn;
          float b0 = 1.f - b1 - b2;
          // The pixel centre is inside the triangle; rounding can push a weight a hair below 0.
          b0 = std::max(b0, 0.f);
          b1 = std::max(b1, 0.f);
          b2 = std::max(b2, 0.f);
          const float sum = b0 + b1 + b2;
          if (sum > 0.f) {
            b0 /= sum;
            b1 /= sum;
            b2 /= sum;
          } else {
            b0 = b1 = b2 = 1.f / 3.f;
          }
          frame.barycentric[3 * i + 0] = b0;
          frame.barycentric[3 * i + 1] = b1;
          frame.barycentric[3 * i + 2] = b2;
          if (uvs) {
            const Eigen::Vector3i& tf = mesh_.uv_faces[f];
            const Eigen::Vector2f uv = b0 * mesh_.uvs[tf[0]] + b1 * mesh_.uvs[tf[1]] + b2 * mesh_.uvs[tf[2]];
            frame.uv[2 * i + 0] = uv.x();
            frame.uv[2 * i + 1] = uv.y();
          }
          frame.view_depth[i] = depth;
          frame.normal_z[i] = s.normal_z;
          frame.mask[i] = 1;
          near = std::min(near, depth);
          far = std::max(far, depth);
        }
      }
      band_near_[band] = near;
      band_far_[band] = far;
    });
  }

  // Renderer.normalize_depth on kaolin's depth (camera z, negative): the object's depth range
  // mapped linearly to [0.5, 1] with 1 = nearest; background stays 0. A range of zero (one
  // flat face parallel to the image) would divide by zero in the reference; here it is 1.
  void normalize_depth(RasterFrame& frame) const {
    float near = std::numeric_limits<float>::infinity(), far = 0.f;
    for (int b = 0; b < bands_; ++b) near = std::min(near, band_near_[b]), far = std::max(far, band_far_[b]);
    const float range = far - near;
    parallel_for(bands_, options_.threads, [&](int band) {
      const std::size_t first = static_cast<std::size_t>(band) * kBandRows * width_;
      const std::size_t last = std::min(frame.pixels(), first + static_cast<std::size_t>(kBandRows) * width_);
      for (std::size_t i = first; i < last; ++i)
        if (frame.mask[i]) frame.depth[i] = range > 0.f ? 0.5f + 0.5f * (far - frame.view_depth[i]) / range : 1.f;
    });
  }

  const Mesh& mesh_;
  const Camera& camera_;
  RasterOptions options_;
  int width_, height_;
  float tx_ = 1.f, ty_ = 1.f;
  Scratch& scratch_;
  std::vector<Eigen::Vector3f>& camera_positions_;
  std::vector<FaceSetup>& faces_;
  std::vector<std::vector<ScreenTriangle>>& chunks_;
  int chunks_tasks_ = 0;
  int bands_ = 0;
  std::vector<std::vector<const ScreenTriangle*>>& band_triangles_;
  std::vector<float>& band_near_;
  std::vector<float>& band_far_;
};

}  // namespace

RasterFrame rasterize(const Mesh& mesh, const Camera& camera) { return rasterize(mesh, camera, RasterOptions{}); }

RasterFrame rasterize(const Mesh& mesh, const Camera& camera, const RasterOptions& options) {
  RasterFrame frame;
  rasterize_into(mesh, camera, frame, options);
  return frame;
}

void rasterize_into(const Mesh& mesh, const Camera& camera, RasterFrame& frame, const RasterOptions& options) {
  Rasterizer(mesh, camera, options).run(frame);
}

std::size_t object_pixel_count(const RasterFrame& frame) {
  std::size_t n = 0;
  for (auto m : frame.mask) n += m != 0;
  return n;
}

void require_object_in_frame(const RasterFrame& frame, const std::string& what) {
  if (object_pixel_count(frame) == 0) fail(what + ": the mesh is out of frame (no object pixel)");
}

}  // namespace texture
