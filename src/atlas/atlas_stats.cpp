#include "atlas/atlas_stats.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>

#include "atlas/lscm.h"
#include "core/error.h"

namespace texture::atlas {

namespace {

int find_root(std::vector<int>& parent, int i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

}  // namespace

double uv_out_of_range(const Mesh& mesh) {
  if (!mesh.has_uvs()) fail("unwrap: mesh has no UVs");
  std::vector<char> used(mesh.uvs.size(), 0);
  for (const auto& t : mesh.uv_faces)
    for (int k = 0; k < 3; ++k)
      if (t[k] >= 0 && t[k] < static_cast<int>(used.size())) used[t[k]] = 1;
  long count = 0, outside = 0;
  for (size_t i = 0; i < used.size(); ++i) {
    if (!used[i]) continue;
    ++count;
    const Eigen::Vector2f& p = mesh.uvs[i];
    if (p.x() < -1e-6 || p.y() < -1e-6 || p.x() > 1 + 1e-6 || p.y() > 1 + 1e-6) ++outside;
  }
  return count ? static_cast<double>(outside) / count : 0.0;
}

UnwrapStats measure_atlas(const Mesh& mesh, int resolution) {
  if (!mesh.has_uvs()) fail("unwrap: mesh has no UVs");
  if (resolution < 1) fail("unwrap: resolution must be positive");
  const int nf = static_cast<int>(mesh.faces.size());
  const int nuv = static_cast<int>(mesh.uvs.size());
  for (const auto& t : mesh.uv_faces)
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || t[k] >= nuv) fail("unwrap: a UV index is out of range");
  UnwrapStats s;
  s.faces = nf;

  std::vector<double> a3(nf), signed_a2(nf);
  for (int f = 0; f < nf; ++f) {
    const Eigen::Vector3d p0 = mesh.positions[mesh.faces[f][0]].cast<double>(),
                          p1 = mesh.positions[mesh.faces[f][1]].cast<double>(),
                          p2 = mesh.positions[mesh.faces[f][2]].cast<double>();
    a3[f] = 0.5 * (p1 - p0).cross(p2 - p0).norm();
    const Eigen::Vector2d t0 = mesh.uvs[mesh.uv_faces[f][0]].cast<double>(),
                          t1 = mesh.uvs[mesh.uv_faces[f][1]].cast<double>(),
                          t2 = mesh.uvs[mesh.uv_faces[f][2]].cast<double>();
    const Eigen::Vector2d d1 = t1 - t0, d2 = t2 - t0;
    signed_a2[f] = 0.5 * (d1.x() * d2.y() - d1.y() * d2.x());
  }
  auto nondeg = [&](int f) { return a3[f] > 1e-14 && std::abs(signed_a2[f]) > 1e-14; };

  // Charts: faces joined through shared UV edges (any two faces using the same UV edge).
  std::vector<int> parent(nf);
  std::iota(parent.begin(), parent.end(), 0);
  // UV edges as sorted (edge key, face) records: each face joins the first face of its edge
  // (a sort instead of a tree keeps millions of faces fast and memory flat).
  std::vector<std::pair<std::uint64_t, int>> edges;
  edges.reserve(3 * static_cast<size_t>(nf));
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const std::uint64_t a = mesh.uv_faces[f][k], b = mesh.uv_faces[f][(k + 1) % 3];
      edges.emplace_back((std::min(a, b) << 32) | std::max(a, b), f);
    }
  std::sort(edges.begin(), edges.end());
  for (size_t i = 0, first = 0; i < edges.size(); ++i) {
    if (edges[i].first != edges[first].first) first = i;
    const int ra = find_root(parent, edges[i].second), rb = find_root(parent, edges[first].second);
    if (ra != rb) parent[ra] = rb;
  }
  std::vector<std::pair<long, long>> orientation(nf, {0, 0});  // per root: (positive, negative)
  std::vector<char> is_root(nf, 0);
  for (int f = 0; f < nf; ++f) {
    const int r = find_root(parent, f);
    is_root[r] = 1;
    auto& o = orientation[r];
    if (!nondeg(f)) continue;
    if (signed_a2[f] > 0) ++o.first;
    if (signed_a2[f] < 0) ++o.second;
  }
  for (int f = 0; f < nf; ++f)
    if (is_root[f]) {
      ++s.charts;
      s.flipped_faces += static_cast<int>(std::min(orientation[f].first, orientation[f].second));
    }

  // Sander's L2 stretch, total UV area normalised to the total 3D area.
  double sum3 = 0, sum2 = 0;
  for (int f = 0; f < nf; ++f) sum3 += a3[f], sum2 += std::abs(signed_a2[f]);
  const double scale = std::sqrt(sum3 / std::max(sum2, 1e-30));
  double l2_sum = 0, weight = 0;
  std::vector<double> gmaxes;
  gmaxes.reserve(nf);
  for (int f = 0; f < nf; ++f) {
    if (!nondeg(f)) continue;
    double gmax = 0, gmin = 0;
    const Eigen::Vector3d q[3] = {mesh.positions[mesh.faces[f][0]].cast<double>(),
                                  mesh.positions[mesh.faces[f][1]].cast<double>(),
                                  mesh.positions[mesh.faces[f][2]].cast<double>()};
    const Eigen::Vector2d t[3] = {mesh.uvs[mesh.uv_faces[f][0]].cast<double>() * scale,
                                  mesh.uvs[mesh.uv_faces[f][1]].cast<double>() * scale,
                                  mesh.uvs[mesh.uv_faces[f][2]].cast<double>() * scale};
    if (!stretch_singular_values(q[0], q[1], q[2], t[0], t[1], t[2], &gmax, &gmin)) continue;
    l2_sum += (gmax * gmax + gmin * gmin) / 2 * a3[f];
    weight += a3[f];
    gmaxes.push_back(gmax);
  }
  s.stretch_l2 = weight > 0 ? std::sqrt(l2_sum / weight) : 0.0;
  if (!gmaxes.empty()) {
    // numpy's default percentile: linear interpolation between closest ranks.
    std::sort(gmaxes.begin(), gmaxes.end());
    const double rank = 0.99 * (gmaxes.size() - 1);
    const size_t lo = static_cast<size_t>(std::floor(rank));
    const size_t hi = std::min(lo + 1, gmaxes.size() - 1);
    s.stretch_max = gmaxes[lo] + (rank - lo) * (gmaxes[hi] - gmaxes[lo]);
  }

  // Texel-centre coverage: texel k's centre sits at k in (uv * res - 0.5) coordinates; a
  // centre counts when strictly inside a face (all three edge functions of one sign).
  const int res = resolution;
  std::vector<std::uint16_t> count(static_cast<size_t>(res) * res, 0);
  for (int f = 0; f < nf; ++f) {
    double px[3], py[3];
    for (int k = 0; k < 3; ++k) {
      px[k] = static_cast<double>(mesh.uvs[mesh.uv_faces[f][k]].x()) * res - 0.5;
      py[k] = static_cast<double>(mesh.uvs[mesh.uv_faces[f][k]].y()) * res - 0.5;
    }
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({px[0], px[1], px[2]}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({py[0], py[1], py[2]}))));
    const int x1 = std::min(res - 1, static_cast<int>(std::ceil(std::max({px[0], px[1], px[2]}))));
    const int y1 = std::min(res - 1, static_cast<int>(std::ceil(std::max({py[0], py[1], py[2]}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double w0 = (px[1] - x) * (py[2] - y) - (py[1] - y) * (px[2] - x);
        const double w1 = (px[2] - x) * (py[0] - y) - (py[2] - y) * (px[0] - x);
        const double w2 = (px[0] - x) * (py[1] - y) - (py[0] - y) * (px[1] - x);
        const bool inside = (w0 > 0 && w1 > 0 && w2 > 0) || (w0 < 0 && w1 < 0 && w2 < 0);
        if (inside) {
          auto& c = count[static_cast<size_t>(y) * res + x];
          if (c < 0xffff) ++c;
        }
      }
  }
  long covered = 0, multiple = 0;
  for (auto c : count) covered += c > 0, multiple += c > 1;
  s.utilization = static_cast<double>(covered) / (static_cast<double>(res) * res);
  s.overlap = static_cast<double>(multiple) / std::max(covered, 1L);
  return s;
}

}  // namespace texture::atlas
