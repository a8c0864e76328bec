#include "atlas/lscm.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

namespace texture::atlas {

namespace {

// Border edges of a chart: edges used by one triangle only, as (a << 32 | b), a < b.
std::vector<std::uint64_t> border_edges(const ChartMesh& chart) {
  std::vector<std::uint64_t> edges, border;
  edges.reserve(chart.triangles.size() * 3);
  for (const auto& t : chart.triangles)
    for (int k = 0; k < 3; ++k) {
      const std::uint64_t a = t[k], b = t[(k + 1) % 3];
      edges.push_back((std::min(a, b) << 32) | std::max(a, b));
    }
  std::sort(edges.begin(), edges.end());
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i == 1) border.push_back(edges[i]);
    i = j;
  }
  return border;
}

// Border vertices of a chart: endpoints of edges used by one triangle only.
std::vector<char> border_vertices(const ChartMesh& chart) {
  std::vector<std::uint64_t> edges;
  edges.reserve(chart.triangles.size() * 3);
  for (const auto& t : chart.triangles)
    for (int k = 0; k < 3; ++k) {
      const std::uint64_t a = t[k], b = t[(k + 1) % 3];
      edges.push_back((std::min(a, b) << 32) | std::max(a, b));
    }
  std::sort(edges.begin(), edges.end());
  std::vector<char> border(chart.positions.size(), 0);
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i == 1) {
      border[edges[i] >> 32] = 1;
      border[edges[i] & 0xffffffffu] = 1;
    }
    i = j;
  }
  return border;
}

// Two far-apart vertices (a double sweep over the border, or over all vertices of a closed
// chart): pinning them fixes LSCM's similarity freedom without biasing the map.
void choose_pins(const ChartMesh& chart, int* p0, int* p1) {
  const std::vector<char> border = border_vertices(chart);
  const bool any_border = std::find(border.begin(), border.end(), 1) != border.end();
  const int n = static_cast<int>(chart.positions.size());
  auto farthest_from = [&](int from) {
    int best = from;
    double best_d = -1;
    for (int i = 0; i < n; ++i) {
      if (any_border && !border[i]) continue;
      const double d = (chart.positions[i] - chart.positions[from]).squaredNorm();
      if (d > best_d) {
        best_d = d;
        best = i;
      }
    }
    return best;
  };
  int start = 0;
  if (any_border)
    while (!border[start]) ++start;
  *p0 = farthest_from(start);
  *p1 = farthest_from(*p0);
  if (*p1 == *p0) *p1 = (*p0 + 1) % n;
}

}  // namespace

bool lscm_flatten(const ChartMesh& chart, std::vector<Eigen::Vector2d>* uv) {
  const int n = static_cast<int>(chart.positions.size());
  uv->assign(n, Eigen::Vector2d::Zero());
  if (n < 3 || chart.triangles.empty()) return false;
  int pin0 = 0, pin1 = 1;
  choose_pins(chart, &pin0, &pin1);
  const double pin_distance = (chart.positions[pin1] - chart.positions[pin0]).norm();
  if (!(pin_distance > 0)) return false;
  const Eigen::Vector2d pinned[2] = {{0.0, 0.0}, {pin_distance, 0.0}};

  // Free unknowns: (u, v) of every vertex but the two pins.
  std::vector<int> column(n, -1);
  int free_count = 0;
  for (int i = 0; i < n; ++i)
    if (i != pin0 && i != pin1) column[i] = free_count++;

  const int rows = 2 * static_cast<int>(chart.triangles.size());
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(12 * chart.triangles.size());
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(rows);
  int row = 0;
  for (const auto& t : chart.triangles) {
    // The triangle in its own plane: x0 at the origin, x1 on the first axis.
    const Eigen::Vector3d &p0 = chart.positions[t[0]], &p1 = chart.positions[t[1]], &p2 = chart.positions[t[2]];
    const Eigen::Vector3d e1 = p1 - p0, e2 = p2 - p0;
    const double l1 = e1.norm();
    const Eigen::Vector3d normal = e1.cross(e2);
    const double area2 = normal.norm();  // twice the area
    if (!(l1 > 0) || !(area2 > 0)) {
      row += 2;
      continue;
    }
    const Eigen::Vector3d ax = e1 / l1, ay = normal.cross(e1).normalized();
    const Eigen::Vector2d x[3] = {{0.0, 0.0}, {l1, 0.0}, {e2.dot(ax), e2.dot(ay)}};
    // Conformality residual g_v - R90 g_u, with g = sum_j value_j * R90 (x_j+2 - x_j+1) / 2A,
    // weighted by sqrt(area): rows sum_j (u_j d_x - v_j d_y) and sum_j (u_j d_y + v_j d_x).
    const double w = 1.0 / std::sqrt(2.0 * area2);
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector2d d = (x[(j + 2) % 3] - x[(j + 1) % 3]) * w;
      const int vtx = t[j];
      const double cu[2] = {d.x(), d.y()}, cv[2] = {-d.y(), d.x()};
      for (int r = 0; r < 2; ++r) {
        if (column[vtx] >= 0) {
          triplets.emplace_back(row + r, 2 * column[vtx], cu[r]);
          triplets.emplace_back(row + r, 2 * column[vtx] + 1, cv[r]);
        } else {
          const Eigen::Vector2d& p = pinned[vtx == pin0 ? 0 : 1];
          rhs[row + r] -= cu[r] * p.x() + cv[r] * p.y();
        }
      }
    }
    row += 2;
  }
  (*uv)[pin0] = pinned[0];
  (*uv)[pin1] = pinned[1];
  if (free_count == 0) return true;

  Eigen::SparseMatrix<double> a(rows, 2 * free_count);
  a.setFromTriplets(triplets.begin(), triplets.end());
  const Eigen::SparseMatrix<double> at = a.transpose();
  const Eigen::SparseMatrix<double> normal_matrix = at * a;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(normal_matrix);
  if (solver.info() != Eigen::Success) return false;
  const Eigen::VectorXd solution = solver.solve(at * rhs);
  if (solver.info() != Eigen::Success) return false;
  for (int i = 0; i < n; ++i) {
    if (column[i] < 0) continue;
    const Eigen::Vector2d p(solution[2 * column[i]], solution[2 * column[i] + 1]);
    if (!std::isfinite(p.x()) || !std::isfinite(p.y())) return false;
    (*uv)[i] = p;
  }
  return true;
}

double interior_total_curvature(const ChartMesh& chart, bool* has_border) {
  const std::vector<char> border = border_vertices(chart);
  *has_border = std::find(border.begin(), border.end(), 1) != border.end();
  std::vector<double> angle_sum(chart.positions.size(), 0.0);
  for (const auto& t : chart.triangles)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d a = chart.positions[t[(k + 1) % 3]] - chart.positions[t[k]];
      const Eigen::Vector3d b = chart.positions[t[(k + 2) % 3]] - chart.positions[t[k]];
      angle_sum[t[k]] += std::atan2(a.cross(b).norm(), a.dot(b));
    }
  double total = 0;
  for (size_t v = 0; v < angle_sum.size(); ++v)
    if (!border[v]) total += 2 * 3.14159265358979323846 - angle_sum[v];
  return std::abs(total);
}

bool border_self_intersects(const ChartMesh& chart, const std::vector<Eigen::Vector2d>& uv) {
  const std::vector<std::uint64_t> border = border_edges(chart);
  const size_t m = border.size();
  if (m < 3) return false;
  Eigen::Vector2d lo(INFINITY, INFINITY), hi(-INFINITY, -INFINITY);
  double length = 0;
  for (auto e : border) {
    const Eigen::Vector2d &a = uv[e >> 32], &b = uv[e & 0xffffffffu];
    lo = lo.cwiseMin(a).cwiseMin(b), hi = hi.cwiseMax(a).cwiseMax(b);
    length += (b - a).norm();
  }
  // About one edge per cell: cell side = mean border edge length, capped to a sane grid.
  const double cell = std::max(length / m, 1e-300);
  const int gx = std::clamp(static_cast<int>((hi.x() - lo.x()) / cell) + 1, 1, 2048);
  const int gy = std::clamp(static_cast<int>((hi.y() - lo.y()) / cell) + 1, 1, 2048);
  const double sx = gx / std::max(hi.x() - lo.x(), 1e-300), sy = gy / std::max(hi.y() - lo.y(), 1e-300);
  std::vector<std::vector<int>> grid(static_cast<size_t>(gx) * gy);
  auto cell_range = [&](double v0, double v1, double origin, double scale, int count, int* c0, int* c1) {
    *c0 = std::clamp(static_cast<int>((std::min(v0, v1) - origin) * scale), 0, count - 1);
    *c1 = std::clamp(static_cast<int>((std::max(v0, v1) - origin) * scale), 0, count - 1);
  };
  auto orient = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
    const double v = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
    return (v > 0) - (v < 0);
  };
  std::vector<int> last_tested(m, -1);
  for (size_t i = 0; i < m; ++i) {
    const int ia = static_cast<int>(border[i] >> 32), ib = static_cast<int>(border[i] & 0xffffffffu);
    const Eigen::Vector2d &a = uv[ia], &b = uv[ib];
    int x0, x1, y0, y1;
    cell_range(a.x(), b.x(), lo.x(), sx, gx, &x0, &x1);
    cell_range(a.y(), b.y(), lo.y(), sy, gy, &y0, &y1);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        auto& bucket = grid[static_cast<size_t>(y) * gx + x];
        for (int j : bucket) {
          if (last_tested[j] == static_cast<int>(i)) continue;
          last_tested[j] = static_cast<int>(i);
          const int ja = static_cast<int>(border[j] >> 32), jb = static_cast<int>(border[j] & 0xffffffffu);
          if (ja == ia || ja == ib || jb == ia || jb == ib) continue;  // neighbours meet at a vertex
          const Eigen::Vector2d &c = uv[ja], &d = uv[jb];
          const int o1 = orient(a, b, c), o2 = orient(a, b, d), o3 = orient(c, d, a), o4 = orient(c, d, b);
          if (o1 * o2 < 0 && o3 * o4 < 0) {
            return true;
          }
        }
        bucket.push_back(static_cast<int>(i));
      }
  }
  return false;
}

bool stretch_singular_values(const Eigen::Vector3d& q1, const Eigen::Vector3d& q2, const Eigen::Vector3d& q3,
                             const Eigen::Vector2d& s1, const Eigen::Vector2d& s2, const Eigen::Vector2d& s3,
                             double* gmax, double* gmin) {
  const double area = 0.5 * ((s2.x() - s1.x()) * (s3.y() - s1.y()) - (s3.x() - s1.x()) * (s2.y() - s1.y()));
  if (!(std::abs(area) > 0)) return false;
  const Eigen::Vector3d ss = (q1 * (s2.y() - s3.y()) + q2 * (s3.y() - s1.y()) + q3 * (s1.y() - s2.y())) / (2 * area);
  const Eigen::Vector3d st = (q1 * (s3.x() - s2.x()) + q2 * (s1.x() - s3.x()) + q3 * (s2.x() - s1.x())) / (2 * area);
  const double a = ss.squaredNorm(), b = ss.dot(st), c = st.squaredNorm();
  const double root = std::sqrt(std::max((a - c) * (a - c) + 4 * b * b, 0.0));
  *gmax = std::sqrt(std::max(0.5 * (a + c + root), 0.0));
  *gmin = std::sqrt(std::max(0.5 * (a + c - root), 0.0));
  return true;
}

ChartDistortion measure_chart(const ChartMesh& chart, const std::vector<Eigen::Vector2d>& uv) {
  ChartDistortion d;
  int positive = 0, negative = 0;
  std::vector<double> signed_area(chart.triangles.size(), 0.0), area3(chart.triangles.size(), 0.0);
  for (size_t i = 0; i < chart.triangles.size(); ++i) {
    const auto& t = chart.triangles[i];
    const Eigen::Vector2d e1 = uv[t[1]] - uv[t[0]], e2 = uv[t[2]] - uv[t[0]];
    signed_area[i] = 0.5 * (e1.x() * e2.y() - e1.y() * e2.x());
    area3[i] = 0.5 * (chart.positions[t[1]] - chart.positions[t[0]])
                         .cross(chart.positions[t[2]] - chart.positions[t[0]])
                         .norm();
    d.area_3d += area3[i];
    d.area_2d += std::abs(signed_area[i]);
    if (area3[i] > 0 && signed_area[i] > 0) ++positive;
    if (area3[i] > 0 && signed_area[i] < 0) ++negative;
  }
  d.orientation = negative > positive ? -1 : 1;
  d.flipped = std::min(positive, negative);
  // A zero-area image of a real triangle is a fold too (it covers nothing, so it gets no colour).
  for (size_t i = 0; i < chart.triangles.size(); ++i)
    if (area3[i] > 0 && signed_area[i] == 0) ++d.flipped;
  if (!(d.area_2d > 0) || !(d.area_3d > 0)) {
    d.stretch_l2 = INFINITY;
    return d;
  }
  const double scale = std::sqrt(d.area_3d / d.area_2d);
  double sum = 0, weight = 0;
  for (size_t i = 0; i < chart.triangles.size(); ++i) {
    const auto& t = chart.triangles[i];
    double gmax = 0, gmin = 0;
    if (!(area3[i] > 0)) continue;
    if (!stretch_singular_values(chart.positions[t[0]], chart.positions[t[1]], chart.positions[t[2]],
                                 uv[t[0]] * scale, uv[t[1]] * scale, uv[t[2]] * scale, &gmax, &gmin)) {
      d.stretch_l2 = INFINITY;
      return d;
    }
    sum += area3[i] * 0.5 * (gmax * gmax + gmin * gmin);
    weight += area3[i];
  }
  d.stretch_l2 = weight > 0 ? std::sqrt(sum / weight) : INFINITY;
  if (!std::isfinite(d.stretch_l2)) d.stretch_l2 = INFINITY;
  return d;
}

}  // namespace texture::atlas
