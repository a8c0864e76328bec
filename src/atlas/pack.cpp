#include "atlas/pack.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <thread>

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

// A point of a w x h footprint after `turns` quarter turns (counter-clockwise).
Eigen::Vector2d turn_point(int turns, int w, int h, const Eigen::Vector2d& p) {
  switch (turns) {
    case 0: return p;
    case 1: return {h - p.y(), p.x()};
    case 2: return {w - p.x(), h - p.y()};
    default: return {p.y(), w - p.x()};
  }
}

// A chart's footprint at one scale, in one of four quarter turns: the texels of its
// conservative raster R, and per row the span of R dilated by the gutter (rows are treated
// as solid between their ends, which costs little for compact charts).
// Quarter turns tried per chart (0 and 90 degrees: the other two add little to a first fit).
constexpr int kTurns = 2;

struct Footprint {
  int width = 0, height = 0;  // gutter margin included
  std::vector<int> lo, hi;    // per row: first and last column of dilate(R), lo > hi if empty
  std::vector<std::array<int, 3>> runs;    // texels of R as row runs (row, first, last)
};

void footprints(const PackChart& chart, const Eigen::Vector2d& extent, double scale, int gutter,
                Footprint out[kTurns]) {
  const int w = static_cast<int>(std::floor(extent.x() * scale + 1e-3)) + 1 + 2 * gutter;
  const int h = static_cast<int>(std::floor(extent.y() * scale + 1e-3)) + 1 + 2 * gutter;
  std::vector<Eigen::Vector2d> local(chart.points.size());
  for (size_t i = 0; i < local.size(); ++i) local[i] = to_local(chart.points[i], scale, gutter);
  std::vector<std::uint8_t> r;
  rasterise(local, chart.triangles, w, h, &r);
  for (int turns = 0; turns < kTurns; ++turns) {
    Footprint& f = out[turns];
    f.width = (turns % 2) ? h : w;
    f.height = (turns % 2) ? w : h;
    std::vector<int> row_lo(f.height, std::numeric_limits<int>::max()), row_hi(f.height, -1);
    f.runs.clear();
    // Walk the turned bitmap row by row (texel (ti, tj) of the turned footprint is texel
    // (tj, h - 1 - ti) of the unturned one after a quarter turn).
    for (int tj = 0; tj < f.height; ++tj) {
      int start = -1;
      for (int ti = 0; ti <= f.width; ++ti) {
        bool set = false;
        if (ti < f.width) {
          const int i = turns ? tj : ti, j = turns ? h - 1 - ti : tj;
          set = r[static_cast<size_t>(j) * w + i] != 0;
        }
        if (set && start < 0) start = ti;
        if (!set && start >= 0) {
          f.runs.push_back({tj, start, ti - 1});
          row_lo[tj] = std::min(row_lo[tj], start);
          row_hi[tj] = std::max(row_hi[tj], ti - 1);
          start = -1;
        }
      }
    }
    // Square dilation of the row spans by the gutter.
    f.lo.assign(f.height, std::numeric_limits<int>::max());
    f.hi.assign(f.height, -1);
    for (int j = 0; j < f.height; ++j) {
      if (row_hi[j] < 0) continue;
      for (int d = std::max(0, j - gutter); d <= std::min(f.height - 1, j + gutter); ++d) {
        f.lo[d] = std::min(f.lo[d], std::max(0, row_lo[j] - gutter));
        f.hi[d] = std::max(f.hi[d], std::min(f.width - 1, row_hi[j] + gutter));
      }
    }
  }
}

struct Placement {
  int turns = 0, x = 0, y = 0, width = 0, height = 0;
};

// The atlas as an occupancy grid with, per texel, the length of the free run starting there
// (so a row span is tested in O(1) and a blocked position skips past the obstacle at once).
// The grid has a `margin` border on every side where only gutters may go.
class Occupancy {
 public:
  // Empties the grid (buffers are kept between trials: fresh pages cost more than the fill).
  void reset(int size) {
    size_ = size;
    occupied_.assign(static_cast<size_t>(size_) * size_, 0);
    run_.resize(static_cast<size_t>(size_) * size_);
    row_max_.resize(size_);
    for (int y = 0; y < size_; ++y) update_row(y);
  }
  int size() const { return size_; }
  int run(int x, int y) const { return run_[static_cast<size_t>(y) * size_ + x]; }
  int row_max(int y) const { return row_max_[y]; }
  void occupy_run(int x0, int x1, int y) {
    std::fill_n(&occupied_[static_cast<size_t>(y) * size_ + x0], x1 - x0 + 1, std::uint8_t{1});
  }
  // Refreshes the free runs of rows y0..y1 after occupy() calls.
  void update_rows(int y0, int y1) {
    for (int y = std::max(0, y0); y <= std::min(size_ - 1, y1); ++y) update_row(y);
  }

 private:
  void update_row(int y) {
    const std::uint8_t* occ = &occupied_[static_cast<size_t>(y) * size_];
    int* run = &run_[static_cast<size_t>(y) * size_];
    int next = 0, best = 0;
    for (int x = size_ - 1; x >= 0; --x) {
      next = occ[x] ? 0 : next + 1;
      run[x] = next;
      best = std::max(best, next);
    }
    row_max_[y] = best;
  }
  int size_ = 0;
  std::vector<std::uint8_t> occupied_;
  std::vector<int> run_;
  std::vector<int> row_max_;
};

// Bottom-left first fit: the lowest, then leftmost, position where the footprint's gutter
// spans cover only free texels. Returns false when there is none at or below `max_y`.
bool first_fit(const Occupancy& occ, const Footprint& f, int max_y, int* best_x, int* best_y) {
  const int n = occ.size();
  if (f.width > n || f.height > n) return false;
  std::vector<int> rows;  // rows with a span, widest first (they fail soonest)
  for (int j = 0; j < f.height; ++j)
    if (f.hi[j] >= f.lo[j]) rows.push_back(j);
  std::stable_sort(rows.begin(), rows.end(), [&](int a, int b) { return f.hi[a] - f.lo[a] > f.hi[b] - f.lo[b]; });
  if (rows.empty()) return false;
  const int widest = f.hi[rows[0]] - f.lo[rows[0]] + 1;
  // The leftmost fit in row y, or -1.
  auto fit_in_row = [&](int y) {
    for (int j : rows)
      if (occ.row_max(y + j) < f.hi[j] - f.lo[j] + 1) return -1;
    if (occ.row_max(y + rows[0]) < widest) return -1;
    size_t first = 0;  // the row that failed last is tried first
    for (int x = 0; x + f.width <= n;) {
      bool fits = true;
      for (size_t k = 0; k < rows.size(); ++k) {
        const int j = rows[(first + k) % rows.size()];
        const int start = x + f.lo[j], need = f.hi[j] - f.lo[j] + 1;
        const int free_run = occ.run(start, y + j);
        if (free_run < need) {
          // The first occupied texel at or after `start` blocks every x up to it.
          x = start + free_run + 1 - f.lo[j];
          first = (first + k) % rows.size();
          fits = false;
          break;
        }
      }
      if (fits) return x;
    }
    return -1;
  };
  // Rows are scanned in steps of a sixteenth of the footprint's height, then the rows just
  // below the first hit are scanned one by one: nearly the exact bottom-left position for a
  // fraction of the work on big charts.
  const int step = std::max(1, f.height / 16);
  const int last = std::min(n - f.height, max_y);
  for (int y = 0; y <= last; y += step) {
    const int x = fit_in_row(y);
    if (x < 0) continue;
    *best_x = x, *best_y = y;
    for (int below = y - 1; below > y - step && below >= 0; --below) {
      const int xb = fit_in_row(below);
      if (xb >= 0) *best_x = xb, *best_y = below;
    }
    return true;
  }
  return false;
}

// Packing at one scale; false when some chart does not fit.
bool try_pack(const std::vector<PackChart>& charts, const std::vector<Eigen::Vector2d>& extents,
              const std::vector<int>& order, double scale, int resolution, int gutter,
              Occupancy& occ, std::vector<Placement>* placements) {
  placements->assign(charts.size(), {});
  // The grid is the atlas with a `gutter` ring around it: a footprint (R plus its gutter
  // margin) must lie in the grid, so R itself lies in the atlas, while gutters may hang over
  // the atlas border.
  occ.reset(resolution + 2 * gutter);
  const int n = occ.size();
  Footprint fp[kTurns];
  for (int index : order) {
    footprints(charts[index], extents[index], scale, gutter, fp);
    int best_turn = -1, best_x = 0, best_y = n;
    for (int turns = 0; turns < kTurns; ++turns) {
      int x = 0, y = 0;
      if (first_fit(occ, fp[turns], best_y - 1, &x, &y) &&
          (y < best_y || (y == best_y && x < best_x))) {
        best_turn = turns, best_x = x, best_y = y;
      }
    }
    if (best_turn < 0) return false;
    const Footprint& f = fp[best_turn];
    for (const auto& run : f.runs) occ.occupy_run(best_x + run[1], best_x + run[2], best_y + run[0]);
    occ.update_rows(best_y, best_y + f.height - 1);
    // Grid coordinates include the margin; atlas texel = grid - margin.
    (*placements)[index] = {best_turn, best_x - gutter, best_y - gutter, f.width, f.height};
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
    if (area < best_area * (1 - 1e-12)) {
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

  // Two scales are tried at a time (one on a second thread): the search is the same whatever
  // the machine, so the atlas is too.
  std::vector<Placement> best_placements;
  Occupancy grids[2];
  auto try_two = [&](double s1, double s2, int g, bool ok[2], std::vector<Placement> out[2]) {
    std::thread second([&] { ok[1] = try_pack(charts, extents, order, s2, resolution, g, grids[1], &out[1]); });
    ok[0] = try_pack(charts, extents, order, s1, resolution, g, grids[0], &out[0]);
    second.join();
  };
  for (int g = gutter;; g = g / 2) {
    // No chart can be denser than filling the whole atlas; first-fit packing reaches about
    // two thirds of that, so the search starts there.
    const double full = total_area > 0 ? resolution / std::sqrt(total_area) : 1.0;
    double hi = full, lo = 0;
    bool ok[2];
    std::vector<Placement> out[2];
    for (double s = full * 0.86; s > full * 1e-4 && lo == 0; s *= 0.9 * 0.9) {
      try_two(s, s * 0.9, g, ok, out);
      if (ok[0]) {
        lo = s, best_placements = out[0];
      } else if (ok[1]) {
        hi = s, lo = s * 0.9, best_placements = out[1];
      } else {
        hi = s * 0.9;
      }
    }
    if (lo > 0) {
      for (int round = 0; round < 4 && hi - lo > 5e-3 * lo; ++round) {
        const double m1 = lo + (hi - lo) / 3, m2 = lo + 2 * (hi - lo) / 3;
        try_two(m2, m1, g, ok, out);
        if (ok[0]) {
          lo = m2, best_placements = out[0];
        } else if (ok[1]) {
          hi = m2, lo = m1, best_placements = out[1];
        } else {
          hi = m1;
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
