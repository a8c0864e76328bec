#include "render/texture_padding.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/error.h"
#include "render/parallel.h"

namespace texture {
namespace {

using render_detail::parallel_for;
constexpr int kLinesPerTask = 64;

// Nearest painted texel of every texel by exact Euclidean distance: the separable algorithm of
// Felzenszwalb & Huttenlocher ("Distance Transforms of Sampled Functions"), extended to keep
// the argmin. Hand-written because the dependency set has no image library with a feature
// (nearest-site) transform -- OpenCV's distanceTransform with labels would do.
// Returns, per texel, the row-major index of its nearest painted texel, or -1 if none.
std::vector<int> nearest_painted(const std::vector<std::uint8_t>& painted, int w, int h) {
  // Pass 1, columns: nearest painted row in the same column (-1 = none).
  std::vector<int> column_source(static_cast<std::size_t>(w) * h, -1);
  parallel_for((w + kLinesPerTask - 1) / kLinesPerTask, 0, [&](int task) {
    const int x_end = std::min(w, (task + 1) * kLinesPerTask);
    for (int x = task * kLinesPerTask; x < x_end; ++x) {
      int last = -1;
      for (int y = 0; y < h; ++y) {
        const std::size_t i = static_cast<std::size_t>(y) * w + x;
        if (painted[i]) last = y;
        column_source[i] = last;
      }
      last = -1;
      for (int y = h - 1; y >= 0; --y) {
        const std::size_t i = static_cast<std::size_t>(y) * w + x;
        if (painted[i]) last = y;
        const int up = column_source[i];
        if (last >= 0 && (up < 0 || last - y < y - up)) column_source[i] = last;
      }
    }
  });
  // Pass 2, rows: lower envelope of the parabolas (x - q)^2 + g(q)^2 over the columns q that
  // have a painted texel.
  std::vector<int> source(static_cast<std::size_t>(w) * h, -1);
  parallel_for((h + kLinesPerTask - 1) / kLinesPerTask, 0, [&](int task) {
    std::vector<int> sites(w), envelope(w);
    std::vector<double> g2(w), bound(w + 1);
    const int y_end = std::min(h, (task + 1) * kLinesPerTask);
    for (int y = task * kLinesPerTask; y < y_end; ++y) {
      const std::size_t row = static_cast<std::size_t>(y) * w;
      int n = 0;
      for (int q = 0; q < w; ++q) {
        const int sy = column_source[row + q];
        if (sy < 0) continue;
        sites[n++] = q;
        g2[q] = static_cast<double>(sy - y) * (sy - y);
      }
      if (n == 0) continue;
      auto meet = [&](int q, int p) {  // where parabola q starts to be below parabola p (q > p)
        return ((g2[q] + double(q) * q) - (g2[p] + double(p) * p)) / (2.0 * (q - p));
      };
      int k = 0;
      envelope[0] = sites[0];
      bound[0] = -std::numeric_limits<double>::infinity();
      bound[1] = std::numeric_limits<double>::infinity();
      for (int j = 1; j < n; ++j) {
        const int q = sites[j];
        double s = meet(q, envelope[k]);
        while (k > 0 && s <= bound[k]) {
          --k;
          s = meet(q, envelope[k]);
        }
        ++k;
        envelope[k] = q;
        bound[k] = s;
        bound[k + 1] = std::numeric_limits<double>::infinity();
      }
      int e = 0;
      for (int x = 0; x < w; ++x) {
        while (bound[e + 1] < x) ++e;
        const int q = envelope[e];
        source[row + x] = column_source[row + q] * w + q;
      }
    }
  });
  return source;
}

}  // namespace

void fill_and_pad_atlas(Image& atlas, const std::vector<std::uint8_t>& painted, int gutter) {
  const int w = atlas.width, h = atlas.height, c = atlas.channels;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  if (w < 1 || h < 1 || c < 1 || atlas.data.size() != n * c) fail("atlas: the texture is empty or inconsistent");
  if (painted.size() != n)
    fail("atlas: the painted mask has " + std::to_string(painted.size()) + " entries for " + std::to_string(n) +
         " texels");
  if (gutter < 0) fail("atlas: the gutter must not be negative");

  std::vector<double> mean(c, 0.0);
  std::size_t count = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (painted[i]) {
      for (int k = 0; k < c; ++k) mean[k] += atlas.data[i * c + k];
      ++count;
    }
  if (count == 0) return;
  for (auto& m : mean) m /= static_cast<double>(count);

  const std::vector<int> source = gutter > 0 ? nearest_painted(painted, w, h) : std::vector<int>(n, -1);
  const double gutter2 = static_cast<double>(gutter) * gutter;
  for (std::size_t i = 0; i < n; ++i) {
    if (painted[i]) continue;
    const int s = source[i];
    bool padded = false;
    if (s >= 0) {
      const double dx = static_cast<double>(s % w) - static_cast<double>(i % w);
      const double dy = static_cast<double>(s / w) - static_cast<double>(i / w);
      if (dx * dx + dy * dy <= gutter2) {
        for (int k = 0; k < c; ++k) atlas.data[i * c + k] = atlas.data[static_cast<std::size_t>(s) * c + k];
        padded = true;
      }
    }
    if (!padded)
      for (int k = 0; k < c; ++k) atlas.data[i * c + k] = static_cast<float>(mean[k]);
  }
}

std::vector<std::uint8_t> chart_coverage(const Mesh& mesh, int texture_size) {
  if (!mesh.has_uvs()) fail("atlas: the mesh has no UVs");
  if (texture_size < 1 || texture_size > 65536) fail("atlas: invalid texture size " + std::to_string(texture_size));
  const int s = texture_size;
  std::vector<std::uint8_t> covered(static_cast<std::size_t>(s) * s, 0);
  const int nt = static_cast<int>(mesh.uvs.size());
  for (const auto& f : mesh.uv_faces) {
    double px[3], py[3];
    bool ok = true;
    for (int k = 0; k < 3; ++k) {
      if (f[k] < 0 || f[k] >= nt) fail("atlas: a UV index is out of range");
      const Eigen::Vector2f& uv = mesh.uvs[f[k]];
      ok = ok && std::isfinite(uv.x()) && std::isfinite(uv.y());
      px[k] = static_cast<double>(uv.x()) * s;          // texel space, x right
      py[k] = (1.0 - static_cast<double>(uv.y())) * s;  // row 0 at v = 1
    }
    if (!ok) continue;
    const double min_x = std::min({px[0], px[1], px[2]}), max_x = std::max({px[0], px[1], px[2]});
    const double min_y = std::min({py[0], py[1], py[2]}), max_y = std::max({py[0], py[1], py[2]});
    if (max_x < 0.0 || max_y < 0.0 || min_x > s || min_y > s) continue;
    const int x0 = std::max(0, static_cast<int>(std::floor(min_x))), x1 = std::min(s - 1, static_cast<int>(std::floor(max_x)));
    const int y0 = std::max(0, static_cast<int>(std::floor(min_y))), y1 = std::min(s - 1, static_cast<int>(std::floor(max_y)));
    const double area = (px[1] - px[0]) * (py[2] - py[0]) - (py[1] - py[0]) * (px[2] - px[0]);
    // Separating-axis test of the texel square against the triangle's three edges: the square
    // misses the triangle when all four corners lie strictly outside one edge. A degenerate
    // (zero-area) triangle is a segment: the square must straddle its line.
    const double sign = area >= 0.0 ? 1.0 : -1.0;
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        bool overlap = true;
        for (int e = 0; e < 3 && overlap; ++e) {
          const int a = e, b = (e + 1) % 3;
          const double ex = px[b] - px[a], ey = py[b] - py[a];
          if (ex == 0.0 && ey == 0.0) continue;
          double lo = std::numeric_limits<double>::infinity(), hi = -lo;
          for (int corner = 0; corner < 4; ++corner) {
            const double cx = x + (corner & 1), cy = y + (corner >> 1);
            const double v = sign * (ex * (cy - py[a]) - ey * (cx - px[a]));
            lo = std::min(lo, v);
            hi = std::max(hi, v);
          }
          overlap = area != 0.0 ? hi >= 0.0 : (hi >= 0.0 && lo <= 0.0);
        }
        if (overlap) covered[static_cast<std::size_t>(y) * s + x] = 1;
      }
  }
  return covered;
}

}  // namespace texture
