#include "atlas/pack.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numeric>

#include "core/error.h"

namespace texture::atlas {

namespace {

double cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

// Andrew's monotone chain.
std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() != b.x() ? a.x() < b.x() : a.y() < b.y();
  });
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) return p;
  std::vector<Eigen::Vector2d> h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

// A chart's footprint at one scale: the conservative raster R (every texel the chart touches)
// and, per column, the lowest texel of R dilated by the gutter and the highest texel of R.
struct Footprint {
  int width = 0, height = 0;  // bitmap size, gutter margin included
  std::vector<int> bottom;    // per column: lowest row of dilate(R, gutter), or INT_MAX if empty
  std::vector<int> top;       // per column: highest row of R, or -1 if empty
};

// Conservative rasterisation: texel (i, j) = [i, i+1] x [j, j+1] is set when the triangle
// touches it (separating axis test), with a small margin for float rounding of the output UVs.
void rasterise(const std::vector<Eigen::Vector2d>& pts, const std::vector<Eigen::Vector3i>& tris, int w, int h,
               std::vector<std::uint8_t>* bitmap) {
  constexpr double kMargin = 1e-3;
  bitmap->assign(static_cast<size_t>(w) * h, 0);
  for (const auto& t : tris) {
    const Eigen::Vector2d v[3] = {pts[t[0]], pts[t[1]], pts[t[2]]};
    const double minx = std::min({v[0].x(), v[1].x(), v[2].x()}), maxx = std::max({v[0].x(), v[1].x(), v[2].x()});
    const double miny = std::min({v[0].y(), v[1].y(), v[2].y()}), maxy = std::max({v[0].y(), v[1].y(), v[2].y()});
    const int i0 = std::max(0, static_cast<int>(std::floor(minx - kMargin)));
    const int i1 = std::min(w - 1, static_cast<int>(std::floor(maxx + kMargin)));
    const int j0 = std::max(0, static_cast<int>(std::floor(miny - kMargin)));
    const int j1 = std::min(h - 1, static_cast<int>(std::floor(maxy + kMargin)));
    // Edge normals and the triangle's extent along each.
    Eigen::Vector2d n[3];
    double lo[3], hi[3];
    for (int e = 0; e < 3; ++e) {
      const Eigen::Vector2d d = v[(e + 1) % 3] - v[e];
      n[e] = Eigen::Vector2d(-d.y(), d.x());
      lo[e] = hi[e] = n[e].dot(v[0]);
      for (int k = 1; k < 3; ++k) {
        lo[e] = std::min(lo[e], n[e].dot(v[k]));
        hi[e] = std::max(hi[e], n[e].dot(v[k]));
      }
    }
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        bool overlap = true;
        for (int e = 0; e < 3 && overlap; ++e) {
          const double cx = n[e].x() * (i + 0.5) + n[e].y() * (j + 0.5);
          const double r = (0.5 + kMargin) * (std::abs(n[e].x()) + std::abs(n[e].y()));
          overlap = cx + r >= lo[e] && cx - r <= hi[e];
        }
        if (overlap) (*bitmap)[static_cast<size_t>(j) * w + i] = 1;
      }
  }
}

// Local texel coordinates of the chart's points before turning: scaled, offset by the gutter.
Eigen::Vector2d to_local(const Eigen::Vector2d& p, double scale, int gutter) {
  return p * scale + Eigen::Vector2d(gutter, gutter);
}

// Texel (i, j) of a w x h bitmap after `turns` quarter turns (counter-clockwise).
void turn_texel(int turns, int w, int h, int i, int j, int* ti, int* tj) {
  switch (turns) {
    case 0: *ti = i, *tj = j; break;
    case 1: *ti = h - 1 - j, *tj = i; break;
    case 2: *ti = w - 1 - i, *tj = h - 1 - j; break;
    default: *ti = j, *tj = w - 1 - i; break;
  }
}
Eigen::Vector2d turn_point(int turns, int w, int h, const Eigen::Vector2d& p) {
  switch (turns) {
    case 0: return p;
    case 1: return {h - p.y(), p.x()};
    case 2: return {w - p.x(), h - p.y()};
    default: return {p.y(), w - p.x()};
  }
}

// The four turned footprints of one chart at one scale.
void footprints(const PackChart& chart, const Eigen::Vector2d& extent, double scale, int gutter,
                Footprint out[4]) {
  const int w = static_cast<int>(std::floor(extent.x() * scale + 1e-3)) + 1 + 2 * gutter;
  const int h = static_cast<int>(std::floor(extent.y() * scale + 1e-3)) + 1 + 2 * gutter;
  std::vector<Eigen::Vector2d> local(chart.points.size());
  for (size_t i = 0; i < local.size(); ++i) local[i] = to_local(chart.points[i], scale, gutter);
  std::vector<std::uint8_t> r;
  rasterise(local, chart.triangles, w, h, &r);
  // Column-wise: lowest texel of R minus the gutter (a square dilation reaches `gutter`
  // columns to each side too), highest texel of R.
  std::vector<int> low(w, std::numeric_limits<int>::max()), high(w, -1);
  for (int turns = 0; turns < 4; ++turns) {
    Footprint& f = out[turns];
    f.width = (turns % 2) ? h : w;
    f.height = (turns % 2) ? w : h;
    std::vector<int> col_low(f.width, std::numeric_limits<int>::max()), col_high(f.width, -1);
    for (int j = 0; j < h; ++j)
      for (int i = 0; i < w; ++i) {
        if (!r[static_cast<size_t>(j) * w + i]) continue;
        int ti, tj;
        turn_texel(turns, w, h, i, j, &ti, &tj);
        col_low[ti] = std::min(col_low[ti], tj);
        col_high[ti] = std::max(col_high[ti], tj);
      }
    f.bottom.assign(f.width, std::numeric_limits<int>::max());
    f.top = col_high;
    for (int c = 0; c < f.width; ++c) {
      if (col_high[c] < 0) continue;
      for (int d = std::max(0, c - gutter); d <= std::min(f.width - 1, c + gutter); ++d)
        f.bottom[d] = std::min(f.bottom[d], col_low[c] - gutter);
    }
  }
}

struct Placement {
  int turns = 0, x = 0, y = 0, width = 0, height = 0;
};

// Tetris packing at one scale; false when some chart does not fit.
bool try_pack_impl(const std::vector<PackChart>& charts, const std::vector<Eigen::Vector2d>& extents,
              const std::vector<int>& order, double scale, int resolution, int gutter,
              std::vector<Placement>* placements);
bool try_pack(const std::vector<PackChart>& charts, const std::vector<Eigen::Vector2d>& extents,
              const std::vector<int>& order, double scale, int resolution, int gutter,
              std::vector<Placement>* placements) {
  auto t0 = std::chrono::steady_clock::now();
  bool ok = try_pack_impl(charts, extents, order, scale, resolution, gutter, placements);
  if (getenv("ATLAS_DEBUG")) fprintf(stderr, "try_pack scale %g ok %d %.3f s\n", scale, ok, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return ok;
}
bool try_pack_impl(const std::vector<PackChart>& charts, const std::vector<Eigen::Vector2d>& extents,
              const std::vector<int>& order, double scale, int resolution, int gutter,
              std::vector<Placement>* placements) {
  placements->assign(charts.size(), {});
  std::vector<int> horizon(resolution, 0);  // first free row of each column
  Footprint fp[4];
  for (int index : order) {
    footprints(charts[index], extents[index], scale, gutter, fp);
    double best_cost = std::numeric_limits<double>::infinity();
    Placement best;
    for (int turns = 0; turns < 4; ++turns) {
      const Footprint& f = fp[turns];
      // Cost of dropping the chart at column x0: the area wasted between the horizon and the
      // chart's bottom profile, ties to the lower top. The gutter margin may hang over the
      // atlas border; the chart itself may not.
      auto evaluate = [&](int x0, Placement* p) {
        int y0 = -gutter;
        long under = 0, bottom_sum = 0;
        int columns = 0;
        for (int c = 0; c < f.width; ++c) {
          const int x = x0 + c;
          if (x < 0 || x >= resolution || f.bottom[c] == std::numeric_limits<int>::max()) continue;
          y0 = std::max(y0, horizon[x] - f.bottom[c]);
          under += horizon[x];
          bottom_sum += f.bottom[c];
          ++columns;
        }
        if (y0 + f.height > resolution + gutter) return std::numeric_limits<double>::infinity();
        *p = {turns, x0, y0, f.width, f.height};
        return static_cast<double>(columns) * y0 + bottom_sum - under + 1e-3 * (y0 + f.height);
      };
      // Coarse to fine: every stride-th column, then every column around the best one. The
      // horizon is piecewise flat at chart scale, so this loses little and saves most work.
      const int first = -gutter, last = resolution + gutter - f.width;
      const int stride = std::clamp(f.width / 4, 1, 8);
      double turn_cost = std::numeric_limits<double>::infinity();
      int turn_x = first;
      Placement p;
      for (int x0 = first; x0 <= last; x0 += stride) {
        const double c = evaluate(x0, &p);
        if (c < turn_cost) turn_cost = c, turn_x = x0;
      }
      if (stride > 1 && std::isfinite(turn_cost))
        for (int x0 = std::max(first, turn_x - stride + 1); x0 <= std::min(last, turn_x + stride - 1); ++x0) {
          const double c = evaluate(x0, &p);
          if (c < turn_cost) turn_cost = c, turn_x = x0;
        }
      if (std::isfinite(turn_cost) && turn_cost < best_cost) {
        best_cost = evaluate(turn_x, &p);
        best = p;
      }
    }
    if (!std::isfinite(best_cost)) return false;
    const Footprint& f = fp[best.turns];
    for (int c = 0; c < f.width; ++c) {
      const int x = best.x + c;
      if (x < 0 || x >= resolution || f.top[c] < 0) continue;
      horizon[x] = std::max(horizon[x], best.y + f.top[c] + 1);
    }
    (*placements)[index] = best;
  }
  return true;
}

}  // namespace

double min_area_box_angle(const std::vector<Eigen::Vector2d>& points) {
  const std::vector<Eigen::Vector2d> hull = convex_hull(points);
  if (hull.size() < 3) {
    if (hull.size() == 2) {
      const Eigen::Vector2d d = hull[1] - hull[0];
      return -std::atan2(d.y(), d.x());
    }
    return 0;
  }
  double best_area = std::numeric_limits<double>::infinity(), best_angle = 0;
  for (size_t e = 0; e < hull.size(); ++e) {
    const Eigen::Vector2d d = hull[(e + 1) % hull.size()] - hull[e];
    const double len = d.norm();
    if (!(len > 0)) continue;
    const Eigen::Vector2d ux = d / len, uy(-ux.y(), ux.x());
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    for (const auto& p : hull) {
      x0 = std::min(x0, p.dot(ux)), x1 = std::max(x1, p.dot(ux));
      y0 = std::min(y0, p.dot(uy)), y1 = std::max(y1, p.dot(uy));
    }
    const double area = (x1 - x0) * (y1 - y0);
    if (area < best_area - 1e-12 * best_area) {
      best_area = area;
      best_angle = -std::atan2(d.y(), d.x());
    }
  }
  return best_angle;
}

PackResult pack_charts(std::vector<PackChart>& charts, int resolution, int gutter) {
  if (resolution < 1) fail("unwrap: resolution must be positive");
  if (gutter < 0) fail("unwrap: gutter must not be negative");
  const size_t n = charts.size();
  PackResult result;
  if (n == 0) return result;
  // Turn each chart to its minimum-area box, lying flat (wider than tall), origin at 0.
  std::vector<Eigen::Vector2d> extents(n);
  double total_area = 0;
  for (size_t c = 0; c < n; ++c) {
    auto& pts = charts[c].points;
    const double angle = min_area_box_angle(pts);
    const double ca = std::cos(angle), sa = std::sin(angle);
    for (auto& p : pts) p = Eigen::Vector2d(ca * p.x() - sa * p.y(), sa * p.x() + ca * p.y());
    Eigen::Vector2d lo(INFINITY, INFINITY), hi(-INFINITY, -INFINITY);
    for (const auto& p : pts) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    if (hi.y() - lo.y() > hi.x() - lo.x()) {
      for (auto& p : pts) p = Eigen::Vector2d(-p.y(), p.x());
      lo = Eigen::Vector2d(INFINITY, INFINITY), hi = Eigen::Vector2d(-INFINITY, -INFINITY);
      for (const auto& p : pts) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    }
    for (auto& p : pts) p -= lo;
    extents[c] = hi - lo;
    for (const auto& t : charts[c].triangles) {
      const Eigen::Vector2d e1 = pts[t[1]] - pts[t[0]], e2 = pts[t[2]] - pts[t[0]];
      total_area += 0.5 * std::abs(e1.x() * e2.y() - e1.y() * e2.x());
    }
  }
  // Largest boxes first (Levy et al.: big charts set the horizon, small ones fill gaps).
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    const double ha = extents[a].y(), hb = extents[b].y();
    return ha != hb ? ha > hb : extents[a].x() > extents[b].x();
  });

  std::vector<Placement> placements, best_placements;
  for (int g = gutter;; g = g / 2) {
    // No chart can be denser than filling the whole atlas; start a bit below that.
    const double full = total_area > 0 ? resolution / std::sqrt(total_area) : 1.0;
    double hi = full, lo = 0, s = full * 0.85;
    // Find a scale that fits, shrinking geometrically.
    for (int tries = 0; tries < 60; ++tries) {
      if (try_pack(charts, extents, order, s, resolution, g, &placements)) {
        lo = s;
        best_placements = placements;
        break;
      }
      hi = s;
      s *= 0.85;
    }
    if (lo > 0) {
      for (int it = 0; it < 6 && hi - lo > 4e-3 * lo; ++it) {
        const double mid = 0.5 * (lo + hi);
        if (try_pack(charts, extents, order, mid, resolution, g, &placements)) {
          lo = mid;
          best_placements = placements;
        } else {
          hi = mid;
        }
      }
      result.texels_per_unit = lo;
      result.gutter = g;
      break;
    }
    if (g == 0) fail("unwrap: " + std::to_string(n) + " charts do not fit a " + std::to_string(resolution) +
                     " texel atlas");
  }
  // Final UVs: scale, turn inside the footprint, offset, normalise to [0, 1].
  const double scale = result.texels_per_unit;
  for (size_t c = 0; c < n; ++c) {
    const Placement& p = best_placements[c];
    const int w = (p.turns % 2) ? p.height : p.width, h = (p.turns % 2) ? p.width : p.height;
    for (auto& pt : charts[c].points) {
      const Eigen::Vector2d t = turn_point(p.turns, w, h, to_local(pt, scale, result.gutter));
      pt = (t + Eigen::Vector2d(p.x, p.y)) / resolution;
      pt = pt.cwiseMax(0.0).cwiseMin(1.0);
    }
  }
  return result;
}

}  // namespace texture::atlas
