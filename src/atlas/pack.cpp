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

constexpr double kMargin = 1e-3;  // texels: float rounding of the output UVs

// The border of a chart: its directed edges (a, b) whose reverse (b, a) is no edge of the chart.
// Interior edges come in opposite pairs (the triangles of a chart share one orientation), so these
// are the outer loop and the loops around holes. Found through a per-vertex list of outgoing edges:
// linear in the chart, no hashing or sorting.
std::vector<std::array<int, 2>> border_edges(const PackChart& chart) {
  const int nv = static_cast<int>(chart.points.size());
  std::vector<int> first(nv + 1, 0);
  for (const auto& t : chart.triangles)
    for (int k = 0; k < 3; ++k) ++first[t[k] + 1];
  std::partial_sum(first.begin(), first.end(), first.begin());
  std::vector<int> head(first.begin(), first.end() - 1), to(first[nv]);
  for (const auto& t : chart.triangles)
    for (int k = 0; k < 3; ++k) to[head[t[k]]++] = t[(k + 1) % 3];
  std::vector<std::array<int, 2>> border;
  for (int a = 0; a < nv; ++a)
    for (int e = first[a]; e < first[a + 1]; ++e) {
      const int b = to[e];
      const bool twin = std::find(to.begin() + first[b], to.begin() + first[b + 1], a) != to.begin() + first[b + 1];
      if (!twin) border.push_back({a, b});
    }
  return border;
}

// Whether the triangles of a chart all turn the same way (ignoring slivers of no area). Only then
// is the chart's region the inside of its border, which footprint_raster relies on; unwrap's charts
// always are (flatten_or_split rejects folds), other callers' may not be.
bool consistently_oriented(const PackChart& chart) {
  double total = 0;
  for (const auto& t : chart.triangles) {
    const Eigen::Vector2d e1 = chart.points[t[1]] - chart.points[t[0]], e2 = chart.points[t[2]] - chart.points[t[0]];
    total += std::abs(e1.x() * e2.y() - e1.y() * e2.x());
  }
  const double tolerance = 1e-9 * total;
  int sign = 0;
  for (const auto& t : chart.triangles) {
    const Eigen::Vector2d e1 = chart.points[t[1]] - chart.points[t[0]], e2 = chart.points[t[2]] - chart.points[t[0]];
    const double a = e1.x() * e2.y() - e1.y() * e2.x();
    if (std::abs(a) <= tolerance) continue;
    const int s = a > 0 ? 1 : -1;
    if (sign == 0) sign = s;
    if (s != sign) return false;
  }
  return true;
}

// Conservative rasterisation of a chart from its border alone: texel (i, j) = [i, i+1] x [j, j+1]
// is set when a border edge touches it (with a small margin) or when its centre is inside the
// border (even-odd rule along the row of centres). For a chart that does not overlap itself this is
// exactly the set of texels its triangles touch: a texel that touches the region either meets its
// border or lies wholly inside it. The cost is the border's length plus the footprint's area in
// texels, whatever the number of triangles inside, so a 4.8M-face atlas costs what a 75k-face one
// does.
void footprint_raster(const std::vector<Eigen::Vector2d>& pts, const std::vector<std::array<int, 2>>& border, int w,
                      int h, std::vector<std::uint8_t>* bitmap, std::vector<std::pair<int, double>>* crossings) {
  bitmap->assign(static_cast<size_t>(w) * h, 0);
  crossings->clear();
  for (const auto& e : border) {
    Eigen::Vector2d p = pts[e[0]], q = pts[e[1]];
    // Row centres j + 0.5 in [min y, max y): each crossing of a closed loop counted once.
    if (p.y() != q.y()) {
      const Eigen::Vector2d& lo = p.y() < q.y() ? p : q;
      const Eigen::Vector2d& hi = p.y() < q.y() ? q : p;
      const int j0 = std::max(0, static_cast<int>(std::ceil(lo.y() - 0.5)));
      const int j1 = std::min(h - 1, static_cast<int>(std::ceil(hi.y() - 0.5)) - 1);
      for (int j = j0; j <= j1; ++j) {
        const double t = (j + 0.5 - lo.y()) / (hi.y() - lo.y());
        crossings->push_back({j, lo.x() + t * (hi.x() - lo.x())});
      }
    }
    // Texels the edge touches, column by column: in column i the edge spans the y range of its part
    // with x in [i - margin, i + 1 + margin].
    if (p.x() > q.x()) std::swap(p, q);
    const double dx = q.x() - p.x();
    const int i0 = std::max(0, static_cast<int>(std::floor(p.x() - kMargin)));
    const int i1 = std::min(w - 1, static_cast<int>(std::floor(q.x() + kMargin)));
    for (int i = i0; i <= i1; ++i) {
      const double xa = std::max(p.x(), i - kMargin), xb = std::min(q.x(), i + 1 + kMargin);
      double ya = p.y(), yb = q.y();
      if (dx > 0) {
        ya = p.y() + (xa - p.x()) / dx * (q.y() - p.y());
        yb = p.y() + (xb - p.x()) / dx * (q.y() - p.y());
      }
      const int j0 = std::max(0, static_cast<int>(std::floor(std::min(ya, yb) - kMargin)));
      const int j1 = std::min(h - 1, static_cast<int>(std::floor(std::max(ya, yb) + kMargin)));
      for (int j = j0; j <= j1; ++j) (*bitmap)[static_cast<size_t>(j) * w + i] = 1;
    }
  }
  std::sort(crossings->begin(), crossings->end());
  for (size_t k = 0; k + 1 < crossings->size();) {
    const int j = (*crossings)[k].first;
    if ((*crossings)[k + 1].first != j) {  // odd count in this row (open border): skip it
      ++k;
      continue;
    }
    // Centres i + 0.5 strictly between the two crossings.
    const int i0 = std::max(0, static_cast<int>(std::floor((*crossings)[k].second - 0.5)) + 1);
    const int i1 = std::min(w - 1, static_cast<int>(std::ceil((*crossings)[k + 1].second - 0.5)) - 1);
    for (int i = i0; i <= i1; ++i) (*bitmap)[static_cast<size_t>(j) * w + i] = 1;
    k += 2;
  }
}

// Conservative rasterisation triangle by triangle (separating axis test per texel): for charts that
// are not consistently oriented, where the border need not bound the region.
void triangle_raster(const std::vector<Eigen::Vector2d>& pts, const std::vector<Eigen::Vector3i>& tris, int w, int h,
                     std::vector<std::uint8_t>* bitmap) {
  bitmap->assign(static_cast<size_t>(w) * h, 0);
  for (const auto& t : tris) {
    const Eigen::Vector2d v[3] = {pts[t[0]], pts[t[1]], pts[t[2]]};
    const double minx = std::min({v[0].x(), v[1].x(), v[2].x()}), maxx = std::max({v[0].x(), v[1].x(), v[2].x()});
    const double miny = std::min({v[0].y(), v[1].y(), v[2].y()}), maxy = std::max({v[0].y(), v[1].y(), v[2].y()});
    const int i0 = std::max(0, static_cast<int>(std::floor(minx - kMargin)));
    const int i1 = std::min(w - 1, static_cast<int>(std::floor(maxx + kMargin)));
    const int j0 = std::max(0, static_cast<int>(std::floor(miny - kMargin)));
    const int j1 = std::min(h - 1, static_cast<int>(std::floor(maxy + kMargin)));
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

// What the packer keeps of a chart between trial scales: its border (or, for a chart whose border
// does not bound it, its triangles) and its extent after turning to the minimum box.
struct ChartShape {
  const PackChart* chart = nullptr;
  Eigen::Vector2d extent;
  bool by_border = true;
  std::vector<std::array<int, 2>> border;
};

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

// Free squares are tracked up to this side (Occupancy): larger ones are rare among the holes where
// the search spends its time, and the cap bounds the update after each placement.
constexpr int kSquareCap = 64;

// A chart's footprint at one scale, in one of four quarter turns: the texels of its conservative
// raster R, and per row the span of R dilated by the gutter (rows are treated as solid between
// their ends, which costs little for compact charts). Quarter turns tried per chart: all four (a
// chart's footprint is not symmetric, and with the fast search the other two turns cost little; on
// the dense bunny atlases they raise utilisation by 0.03, docs/PERFORMANCE.md "Dense meshes").
constexpr int kTurns = 4;

struct Footprint {
  int width = 0, height = 0;  // gutter margin included
  std::vector<int> lo,
      hi;                                // per row: first and last column of dilate(R), lo > hi if empty
  std::vector<std::array<int, 3>> runs;  // texels of R as row runs (row, first, last)
  std::vector<int> rows;                 // rows with a span, widest first (they fail soonest)
  // The largest square (side up to kSquareCap) inside the spans, at (core_x, core_y): the atlas
  // must have a free square of that side there, which rules out most positions at once.
  int core = 0, core_x = 0, core_y = 0;
};

// Per-thread buffers reused from chart to chart.
struct Scratch {
  std::vector<Eigen::Vector2d> local;
  std::vector<std::uint8_t> raster;
  std::vector<std::pair<int, double>> crossings;
  std::vector<int> row_lo, row_hi;
  std::vector<int> square_row, square_above;
};

void footprints(const ChartShape& shape, double scale, int gutter, Scratch& s, Footprint out[kTurns]) {
  const PackChart& chart = *shape.chart;
  const int w = static_cast<int>(std::floor(shape.extent.x() * scale + 1e-3)) + 1 + 2 * gutter;
  const int h = static_cast<int>(std::floor(shape.extent.y() * scale + 1e-3)) + 1 + 2 * gutter;
  s.local.resize(chart.points.size());
  for (size_t i = 0; i < s.local.size(); ++i) s.local[i] = to_local(chart.points[i], scale, gutter);
  if (shape.by_border)
    footprint_raster(s.local, shape.border, w, h, &s.raster, &s.crossings);
  else
    triangle_raster(s.local, chart.triangles, w, h, &s.raster);
  const std::vector<std::uint8_t>& r = s.raster;
  for (int turns = 0; turns < kTurns; ++turns) {
    Footprint& f = out[turns];
    f.width = (turns % 2) ? h : w;
    f.height = (turns % 2) ? w : h;
    s.row_lo.assign(f.height, std::numeric_limits<int>::max());
    s.row_hi.assign(f.height, -1);
    f.runs.clear();
    // Walk the turned bitmap row by row: texel (ti, tj) of the turned footprint is texel
    // (tj, h-1-ti), (w-1-ti, h-1-tj) or (w-1-tj, ti) of the unturned one after one, two or three
    // quarter turns (the inverse of turn_point).
    for (int tj = 0; tj < f.height; ++tj) {
      int start = -1;
      for (int ti = 0; ti <= f.width; ++ti) {
        bool set = false;
        if (ti < f.width) {
          int i = ti, j = tj;
          if (turns == 1) i = tj, j = h - 1 - ti;
          if (turns == 2) i = w - 1 - ti, j = h - 1 - tj;
          if (turns == 3) i = w - 1 - tj, j = ti;
          set = r[static_cast<size_t>(j) * w + i] != 0;
        }
        if (set && start < 0) start = ti;
        if (!set && start >= 0) {
          f.runs.push_back({tj, start, ti - 1});
          s.row_lo[tj] = std::min(s.row_lo[tj], start);
          s.row_hi[tj] = std::max(s.row_hi[tj], ti - 1);
          start = -1;
        }
      }
    }
    // Square dilation of the row spans by the gutter.
    f.lo.assign(f.height, std::numeric_limits<int>::max());
    f.hi.assign(f.height, -1);
    for (int j = 0; j < f.height; ++j) {
      if (s.row_hi[j] < 0) continue;
      for (int d = std::max(0, j - gutter); d <= std::min(f.height - 1, j + gutter); ++d) {
        f.lo[d] = std::min(f.lo[d], std::max(0, s.row_lo[j] - gutter));
        f.hi[d] = std::max(f.hi[d], std::min(f.width - 1, s.row_hi[j] + gutter));
      }
    }
    f.rows.clear();
    for (int j = 0; j < f.height; ++j)
      if (f.hi[j] >= f.lo[j]) f.rows.push_back(j);
    std::stable_sort(f.rows.begin(), f.rows.end(), [&](int a, int b) { return f.hi[a] - f.lo[a] > f.hi[b] - f.lo[b]; });
    // Largest square inside the spans: q(i, j) = side of the largest square with its lower left
    // corner at (i, j), from the row above and the texel to the right.
    s.square_above.assign(f.width + 1, 0);
    s.square_row.assign(f.width + 1, 0);
    f.core = 0;
    for (int j = f.height - 1; j >= 0; --j) {
      s.square_row[f.width] = 0;
      for (int i = f.width - 1; i >= 0; --i) {
        const bool in = f.lo[j] <= i && i <= f.hi[j];
        const int q =
            in ? std::min(kSquareCap, 1 + std::min({s.square_row[i + 1], s.square_above[i], s.square_above[i + 1]}))
               : 0;
        s.square_row[i] = q;
        if (q > f.core) f.core = q, f.core_x = i, f.core_y = j;
      }
      std::swap(s.square_row, s.square_above);
    }
  }
}

struct Placement {
  int turns = 0, x = 0, y = 0, width = 0, height = 0;
};

// The atlas as an occupancy grid with, per texel, the length of the free run starting there (a row
// span is tested in O(1)), per block of kBlock texels of a row the longest of those runs (the next
// position where a span fits is found by skipping whole blocks, not by hopping over every small
// obstacle), and per row its longest run. The grid has a `margin` border on every side where only
// gutters may go.
class Occupancy {
 public:
  static constexpr int kBlock = 32;
  // Empties the grid (buffers are kept between trials: fresh pages cost more than the fill).
  void reset(int size) {
    size_ = size;
    blocks_ = (size + kBlock - 1) / kBlock;
    occupied_.assign(static_cast<size_t>(size_) * size_, 0);
    run_.resize(static_cast<size_t>(size_) * size_);
    block_max_.resize(static_cast<size_t>(size_) * blocks_);
    row_max_.resize(size_);
    lowest_.assign(size_ + 2, 0);
    for (int y = 0; y < size_; ++y) update_row(y);
    square_.resize(static_cast<size_t>(size_) * size_);
    square_block_max_.resize(static_cast<size_t>(size_) * blocks_);
    square_row_max_.resize(size_);
    lowest_square_.assign(kSquareCap + 2, 0);
    update_squares(0, size_ - 1, 0, size_ - 1);
  }
  int size() const { return size_; }
  int run(int x, int y) const { return run_[static_cast<size_t>(y) * size_ + x]; }
  int row_max(int y) const { return row_max_[y]; }
  // The smallest x' >= x where a free run of `need` texels starts in row y, or -1.
  int next_fit(int y, int x, int need) const {
    const int* run = &run_[static_cast<size_t>(y) * size_];
    const int* bmax = &block_max_[static_cast<size_t>(y) * blocks_];
    while (x + need <= size_) {
      const int b = x / kBlock;
      if (bmax[b] < need) {
        x = (b + 1) * kBlock;
        continue;
      }
      const int end = std::min(size_, (b + 1) * kBlock);
      for (; x < end; ++x)
        if (run[x] >= need) return x;
    }
    return -1;
  }
  // The lowest row with a free run of `need` texels (size() if none). Rows only fill up during a
  // trial, so the answer only moves up and is kept.
  int lowest_row_with(int need) {
    int& y = lowest_[std::min(need, size_ + 1)];
    while (y < size_ && row_max_[y] < need) ++y;
    return y;
  }
  // The smallest x' >= x where a free square of side `side` has its lower left corner in row y, or
  // -1.
  int next_square(int y, int x, int side) const {
    const std::uint8_t* q = &square_[static_cast<size_t>(y) * size_];
    const int* bmax = &square_block_max_[static_cast<size_t>(y) * blocks_];
    while (x + side <= size_) {
      const int b = x / kBlock;
      if (bmax[b] < side) {
        x = (b + 1) * kBlock;
        continue;
      }
      const int end = std::min(size_, (b + 1) * kBlock);
      for (; x < end; ++x)
        if (q[x] >= side) return x;
    }
    return -1;
  }
  int square(int x, int y) const { return square_[static_cast<size_t>(y) * size_ + x]; }
  int row_square_max(int y) const { return square_row_max_[y]; }
  int lowest_row_with_square(int side) {
    int& y = lowest_square_[std::min(side, kSquareCap + 1)];
    while (y < size_ && square_row_max_[y] < side) ++y;
    return y;
  }
  // Refreshes the free squares after texels in [x0, x1] x [y0, y1] were occupied: only squares with
  // their corner below and left of that box, within kSquareCap of it, change.
  void update_squares(int x0, int x1, int y0, int y1) {
    const int xa = std::max(0, x0 - kSquareCap), xb = std::min(size_ - 1, x1);
    const int ya = std::max(0, y0 - kSquareCap), yb = std::min(size_ - 1, y1);
    for (int y = yb; y >= ya; --y) {
      const std::uint8_t* occ = &occupied_[static_cast<size_t>(y) * size_];
      std::uint8_t* q = &square_[static_cast<size_t>(y) * size_];
      const std::uint8_t* above = y + 1 < size_ ? &square_[static_cast<size_t>(y + 1) * size_] : nullptr;
      for (int x = xb; x >= xa; --x) {
        if (occ[x]) {
          q[x] = 0;
          continue;
        }
        const int right = x + 1 < size_ ? q[x + 1] : 0;
        const int up = above ? above[x] : 0, diagonal = above && x + 1 < size_ ? above[x + 1] : 0;
        q[x] = static_cast<std::uint8_t>(std::min(kSquareCap, 1 + std::min({right, up, diagonal})));
      }
      int* bmax = &square_block_max_[static_cast<size_t>(y) * blocks_];
      int best = 0;
      for (int b = 0; b < blocks_; ++b) {
        if (b * kBlock <= xb && (b + 1) * kBlock > xa) {
          int m = 0;
          for (int x = b * kBlock; x < std::min(size_, (b + 1) * kBlock); ++x) m = std::max(m, int{q[x]});
          bmax[b] = m;
        }
        best = std::max(best, bmax[b]);
      }
      square_row_max_[y] = best;
    }
  }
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
    int* bmax = &block_max_[static_cast<size_t>(y) * blocks_];
    int next = 0, best = 0;
    for (int b = blocks_ - 1; b >= 0; --b) {
      int block_best = 0;
      for (int x = std::min(size_, (b + 1) * kBlock) - 1; x >= b * kBlock; --x) {
        next = occ[x] ? 0 : next + 1;
        run[x] = next;
        block_best = std::max(block_best, next);
      }
      bmax[b] = block_best;
      best = std::max(best, block_best);
    }
    row_max_[y] = best;
  }
  int size_ = 0, blocks_ = 0;
  std::vector<std::uint8_t> occupied_;
  std::vector<int> run_;
  std::vector<int> block_max_;
  std::vector<int> row_max_;
  std::vector<int> lowest_;
  std::vector<std::uint8_t> square_;  // side of the largest free square with its lower left corner here
  std::vector<int> square_block_max_, square_row_max_, lowest_square_;
};

// Bottom-left first fit: the lowest, then leftmost, position where the footprint's gutter spans
// cover only free texels. Returns false when there is none at or below `max_y`.
bool first_fit(Occupancy& occ, const Footprint& f, int max_y, int* best_x, int* best_y) {
  const int n = occ.size();
  if (f.width > n || f.height > n || f.rows.empty()) return false;
  const std::vector<int>& rows = f.rows;
  const int count = static_cast<int>(rows.size());
  auto span = [&](int j) { return f.hi[j] - f.lo[j] + 1; };
  // The leftmost fit in row y, or -1. A row that blocks position x tells, through next_fit, the
  // next position where that row fits; every position in between fails, so x jumps there and that
  // row is tried first again.
  auto fit_in_row = [&](int y) {
    if (occ.row_square_max(y + f.core_y) < f.core) return -1;
    // Widest first: a row without room for its span rules y out at once.
    for (int j : rows)
      if (occ.row_max(y + j) < span(j)) return -1;
    int x = 0, first = 0;
    for (;;) {
      if (x + f.width > n) return -1;
      if (occ.square(x + f.core_x, y + f.core_y) < f.core) {
        const int next = occ.next_square(y + f.core_y, x + f.core_x + 1, f.core);
        if (next < 0) return -1;
        x = next - f.core_x;
        continue;
      }
      bool fits = true;
      for (int k = 0; k < count; ++k) {
        int index = first + k;
        if (index >= count) index -= count;
        const int j = rows[index];
        const int start = x + f.lo[j];
        if (occ.run(start, y + j) < span(j)) {
          const int next = occ.next_fit(y + j, start + 1, span(j));
          if (next < 0) return -1;
          x = next - f.lo[j];
          first = index;
          fits = false;
          break;
        }
      }
      if (fits) return x;
    }
  };
  // No row below the lowest one where each span could lie at all.
  int y0 = 0;
  for (int j : rows) y0 = std::max(y0, occ.lowest_row_with(span(j)) - j);
  y0 = std::max(y0, occ.lowest_row_with_square(f.core) - f.core_y);
  const int last = std::min(n - f.height, max_y);
  for (int y = y0; y <= last; ++y) {
    const int x = fit_in_row(y);
    if (x >= 0) {
      *best_x = x, *best_y = y;
      return true;
    }
  }
  return false;
}

// Packing at one scale; false when some chart does not fit.
bool try_pack(const std::vector<ChartShape>& shapes, const std::vector<int>& order, double scale, int resolution,
              int gutter, Occupancy& occ, std::vector<Placement>* placements) {
  placements->assign(shapes.size(), {});
  // The grid is the atlas with a `gutter` ring around it: a footprint (R plus its gutter margin)
  // must lie in the grid, so R itself lies in the atlas, while gutters may hang over the atlas
  // border.
  occ.reset(resolution + 2 * gutter);
  const int n = occ.size();
  Footprint fp[kTurns];
  Scratch scratch;
  for (int index : order) {
    footprints(shapes[index], scale, gutter, scratch, fp);
    int best_turn = -1, best_x = 0, best_y = n;
    for (int turns = 0; turns < kTurns; ++turns) {
      int x = 0, y = 0;
      if (first_fit(occ, fp[turns], best_y - 1, &x, &y) && (y < best_y || (y == best_y && x < best_x))) {
        best_turn = turns, best_x = x, best_y = y;
      }
    }
    if (best_turn < 0) return false;
    const Footprint& f = fp[best_turn];
    for (const auto& run : f.runs) occ.occupy_run(best_x + run[1], best_x + run[2], best_y + run[0]);
    occ.update_rows(best_y, best_y + f.height - 1);
    occ.update_squares(best_x, best_x + f.width - 1, best_y, best_y + f.height - 1);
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
  // What every trial scale needs of a chart, found once: its border (linear in the chart).
  std::vector<ChartShape> shapes(n);
  for (size_t c = 0; c < n; ++c) {
    for (const auto& t : charts[c].triangles)
      if (t.minCoeff() < 0 || t.maxCoeff() >= static_cast<int>(charts[c].points.size()))
        fail("unwrap: chart triangle index out of range");
    shapes[c].chart = &charts[c];
    shapes[c].extent = extents[c];
    shapes[c].by_border = consistently_oriented(charts[c]);
    if (shapes[c].by_border) shapes[c].border = border_edges(charts[c]);
  }
  // Largest boxes first (Levy et al.: big charts set the horizon, small ones fill gaps).
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    const double ha = extents[a].y(), hb = extents[b].y();
    return ha != hb ? ha > hb : extents[a].x() > extents[b].x();
  });

  // Two scales are tried at a time (one on a second thread): the search is the same whatever the
  // machine, so the atlas is too.
  std::vector<Placement> best_placements;
  Occupancy grids[2];
  auto try_two = [&](double s1, double s2, int g, bool ok[2], std::vector<Placement> out[2]) {
    std::thread second([&] { ok[1] = try_pack(shapes, order, s2, resolution, g, grids[1], &out[1]); });
    ok[0] = try_pack(shapes, order, s1, resolution, g, grids[0], &out[0]);
    second.join();
  };
  for (int g = gutter;; g = g / 2) {
    // No chart can be denser than filling the whole atlas; first-fit packing reaches about two
    // thirds of that, so the search starts there.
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
    if (g == 0)
      fail("unwrap: " + std::to_string(n) + " charts do not fit a " + std::to_string(resolution) + " texel atlas");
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
