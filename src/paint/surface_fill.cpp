#include "paint/surface_fill.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <utility>

#include "core/error.h"
#include "core/stopwatch.h"
#include "render/parallel.h"
#include "render/texture_padding.h"

namespace texture {
namespace {

using render_detail::parallel_for;

// Faces whose UVs continue across a shared mesh edge belong to one chart; the other shared
// edges are seams, kept with both sides' UV end points (in the same position order).
struct Seam {
  Eigen::Vector2f a1, b1, a2, b2;
};

struct Charts {
  std::vector<int> face_chart;
  std::vector<Seam> seams;
};

int find_root(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

Charts find_charts(const Mesh& mesh) {
  const int nf = static_cast<int>(mesh.faces.size());
  struct EdgeUse {
    std::uint64_t key;
    int face, corner;  // edge from corner to corner + 1
  };
  std::vector<EdgeUse> uses;
  uses.reserve(3 * static_cast<std::size_t>(nf));
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const auto p = static_cast<std::uint32_t>(mesh.faces[f][k]);
      const auto q = static_cast<std::uint32_t>(mesh.faces[f][(k + 1) % 3]);
      if (p == q) continue;
      uses.push_back({(std::uint64_t{std::min(p, q)} << 32) | std::max(p, q), f, k});
    }
  std::sort(uses.begin(), uses.end(), [](const EdgeUse& a, const EdgeUse& b) {
    return a.key != b.key ? a.key < b.key : a.face < b.face;
  });
  std::vector<int> parent(nf);
  std::iota(parent.begin(), parent.end(), 0);
  Charts out;
  for (std::size_t i = 0; i < uses.size();) {
    std::size_t j = i;
    while (j < uses.size() && uses[j].key == uses[i].key) ++j;
    for (std::size_t a = i; a < j; ++a)
      for (std::size_t b = a + 1; b < j; ++b) {
        const EdgeUse& e = uses[a];
        const EdgeUse& g = uses[b];
        const int p0 = mesh.faces[e.face][e.corner];
        const Eigen::Vector2f& a1 = mesh.uvs[mesh.uv_faces[e.face][e.corner]];
        const Eigen::Vector2f& b1 = mesh.uvs[mesh.uv_faces[e.face][(e.corner + 1) % 3]];
        const bool same_order = mesh.faces[g.face][g.corner] == p0;
        const Eigen::Vector2f& a2 = mesh.uvs[mesh.uv_faces[g.face][same_order ? g.corner : (g.corner + 1) % 3]];
        const Eigen::Vector2f& b2 = mesh.uvs[mesh.uv_faces[g.face][same_order ? (g.corner + 1) % 3 : g.corner]];
        if (a1 == a2 && b1 == b2)
          parent[find_root(parent, e.face)] = find_root(parent, g.face);
        else
          out.seams.push_back({a1, b1, a2, b2});
      }
    i = j;
  }
  out.face_chart.resize(nf);
  for (int f = 0; f < nf; ++f) out.face_chart[f] = find_root(parent, f);
  return out;
}

Eigen::Vector2f to_pixels(const Eigen::Vector2f& uv, int w, int h) { return {uv.x() * w, (1.f - uv.y()) * h}; }

// Chart of every texel a UV triangle touches (conservatively: the texel's square overlaps the
// triangle, as render/texture_padding.h's chart_coverage counts it), -1 elsewhere.
std::vector<int> texel_charts(const Mesh& mesh, const std::vector<int>& face_chart, int w, int h) {
  std::vector<int> chart(static_cast<std::size_t>(w) * h, -1);
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    std::array<Eigen::Vector2f, 3> p;
    for (int k = 0; k < 3; ++k) p[k] = to_pixels(mesh.uvs[mesh.uv_faces[f][k]], w, h);
    const float area = (p[1] - p[0]).x() * (p[2] - p[0]).y() - (p[1] - p[0]).y() * (p[2] - p[0]).x();
    if (!(std::fabs(area) > 0.f)) continue;
    const float sign = area > 0 ? 1.f : -1.f;
    const float fx0 = std::min({p[0].x(), p[1].x(), p[2].x()}), fx1 = std::max({p[0].x(), p[1].x(), p[2].x()});
    const float fy0 = std::min({p[0].y(), p[1].y(), p[2].y()}), fy1 = std::max({p[0].y(), p[1].y(), p[2].y()});
    const int x0 = std::max(0, static_cast<int>(std::floor(fx0)));
    const int x1 = std::min(w - 1, static_cast<int>(std::floor(fx1)));
    const int y0 = std::max(0, static_cast<int>(std::floor(fy0)));
    const int y1 = std::min(h - 1, static_cast<int>(std::floor(fy1)));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        // Separating axes: the box's axes (the bounding box above) and the three edge normals.
        bool overlaps = true;
        for (int k = 0; k < 3 && overlaps; ++k) {
          const Eigen::Vector2f a = p[k], d = p[(k + 1) % 3] - p[k];
          float best = -1e30f;
          for (int c = 0; c < 4; ++c) {
            const float cx = static_cast<float>(x + (c & 1)) - a.x(), cy = static_cast<float>(y + (c >> 1)) - a.y();
            best = std::max(best, sign * (d.x() * cy - d.y() * cx));
          }
          overlaps = best >= 0.f;
        }
        if (overlaps && chart[static_cast<std::size_t>(y) * w + x] < 0)
          chart[static_cast<std::size_t>(y) * w + x] = face_chart[f];
      }
  }
  return chart;
}

// One level of the texel graph. Nodes are texels (level 0) or 2^k x 2^k blocks of one chart;
// fixed nodes hold painted colour (at coarser levels: the mean of their fixed children).
// Only free nodes have neighbours (a neighbour may be fixed); duplicates weigh more, as a
// longer shared border should.
struct Level {
  int width = 0, height = 0;
  std::vector<int> cell, chart;  // per node: y * width + x at this level, chart id
  std::vector<std::uint8_t> fixed;
  std::vector<float> value;  // channels per node
  std::vector<int> offset, neighbour;
  std::vector<int> parent;  // node of the next coarser level
  std::size_t free_count = 0;
};

// fixed[] values: 0 free, 1 fixed, kUnreached (level 0 only) free but with no path to a fixed
// node: it takes no part in the solve.
constexpr std::uint8_t kUnreached = 2;

void build_csr(Level& level, std::vector<std::pair<int, int>>& edges) {
  const std::size_t n = level.fixed.size();
  level.offset.assign(n + 1, 0);
  for (const auto& e : edges) ++level.offset[e.first + 1];
  for (std::size_t i = 0; i < n; ++i) level.offset[i + 1] += level.offset[i];
  level.neighbour.resize(edges.size());
  std::vector<int> at(level.offset.begin(), level.offset.end() - 1);
  for (const auto& e : edges) level.neighbour[at[e.first]++] = e.second;
  edges.clear();
  edges.shrink_to_fit();
}

Level coarsen(Level& fine, int channels) {
  Level coarse;
  coarse.width = std::max(1, (fine.width + 1) / 2);
  coarse.height = std::max(1, (fine.height + 1) / 2);
  std::vector<int> head(static_cast<std::size_t>(coarse.width) * coarse.height, -1), next;
  const std::size_t n = fine.fixed.size();
  fine.parent.assign(n, -1);
  std::vector<int> fixed_children;
  for (std::size_t i = 0; i < n; ++i) {
    if (fine.fixed[i] == kUnreached) continue;
    const int x = fine.cell[i] % fine.width, y = fine.cell[i] / fine.width;
    const int c = (y / 2) * coarse.width + x / 2;
    int node = head[c];
    while (node >= 0 && coarse.chart[node] != fine.chart[i]) node = next[node];
    if (node < 0) {
      node = static_cast<int>(coarse.chart.size());
      coarse.cell.push_back(c);
      coarse.chart.push_back(fine.chart[i]);
      coarse.fixed.push_back(0);
      coarse.value.resize(coarse.value.size() + channels, 0.f);
      fixed_children.push_back(0);
      next.push_back(head[c]);
      head[c] = node;
    }
    fine.parent[i] = node;
    if (fine.fixed[i]) {
      coarse.fixed[node] = 1;
      ++fixed_children[node];
      for (int ch = 0; ch < channels; ++ch) coarse.value[node * channels + ch] += fine.value[i * channels + ch];
    }
  }
  for (std::size_t node = 0; node < coarse.fixed.size(); ++node) {
    if (coarse.fixed[node])
      for (int ch = 0; ch < channels; ++ch)
        coarse.value[node * channels + ch] /= static_cast<float>(fixed_children[node]);
    else
      ++coarse.free_count;
  }
  std::vector<std::pair<int, int>> edges;
  for (std::size_t i = 0; i < n; ++i) {
    const int p = fine.parent[i];
    if (fine.fixed[i] || coarse.fixed[p]) continue;
    for (int k = fine.offset[i]; k < fine.offset[i + 1]; ++k) {
      const int q = fine.parent[fine.neighbour[k]];
      if (q >= 0 && q != p) edges.emplace_back(p, q);
    }
  }
  build_csr(coarse, edges);
  return coarse;
}

// Jacobi sweeps of the graph Laplace equation (each free node the mean of its neighbours).
// Returns the largest change of the last sweep.
float relax(Level& level, int channels, int sweeps, int threads) {
  const int n = static_cast<int>(level.fixed.size());
  std::vector<float> next = level.value;
  constexpr int kChunk = 4096;
  const int tasks = (n + kChunk - 1) / kChunk;
  std::vector<float> change(tasks, 0.f);
  for (int s = 0; s < sweeps; ++s) {
    parallel_for(tasks, threads, [&](int t) {
      float largest = 0.f;
      const int end = std::min(n, (t + 1) * kChunk);
      for (int i = t * kChunk; i < end; ++i) {
        const int b = level.offset[i], e = level.offset[i + 1];
        if (level.fixed[i] || b == e) continue;
        float sum[4] = {0.f, 0.f, 0.f, 0.f};
        for (int k = b; k < e; ++k)
          for (int ch = 0; ch < channels; ++ch) sum[ch] += level.value[level.neighbour[k] * channels + ch];
        for (int ch = 0; ch < channels; ++ch) {
          const float v = sum[ch] / static_cast<float>(e - b);
          largest = std::max(largest, std::fabs(v - level.value[i * channels + ch]));
          next[i * channels + ch] = v;
        }
      }
      change[t] = largest;
    });
    level.value.swap(next);
    std::copy(level.value.begin(), level.value.end(), next.begin());
  }
  return change.empty() ? 0.f : *std::max_element(change.begin(), change.end());
}

}  // namespace

std::vector<std::uint8_t> fill_from_surface(const Mesh& mesh, Image& atlas, const std::vector<std::uint8_t>& painted,
                                            int threads, SurfaceFillStats* stats) {
  const auto start = SteadyClock::now();
  if (!mesh.has_uvs()) fail("surface fill: the mesh has no UVs");
  const int w = atlas.width, h = atlas.height, channels = atlas.channels;
  if (atlas.empty() || channels < 1 || channels > 4) fail("surface fill: the atlas must have 1 to 4 channels");
  if (painted.size() != static_cast<std::size_t>(w) * h)
    fail("surface fill: the painted mask does not match the atlas");
  const Charts charts = find_charts(mesh);
  const std::vector<int> chart = texel_charts(mesh, charts.face_chart, w, h);

  // Level 0: every unpainted chart texel, and the painted texels next to them.
  Level level0;
  level0.width = w;
  level0.height = h;
  std::vector<int> node_of(static_cast<std::size_t>(w) * h, -1);
  auto node_at = [&](std::size_t t) {
    if (node_of[t] < 0) {
      node_of[t] = static_cast<int>(level0.cell.size());
      level0.cell.push_back(static_cast<int>(t));
      level0.chart.push_back(chart[t]);
      level0.fixed.push_back(painted[t] ? 1 : 0);
      for (int ch = 0; ch < channels; ++ch) level0.value.push_back(atlas.data[t * channels + ch]);
    }
    return node_of[t];
  };
  std::vector<std::pair<int, int>> edges;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t t = static_cast<std::size_t>(y) * w + x;
      if (chart[t] < 0 || painted[t]) continue;
      const int i = node_at(t);
      const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4; ++k) {
        const int nx = x + dx[k], ny = y + dy[k];
        if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
        const std::size_t u = static_cast<std::size_t>(ny) * w + nx;
        if (chart[u] == chart[t]) edges.emplace_back(i, node_at(u));
      }
    }
  // Across seams: the texels along both sides of a shared edge, two samples per texel of its
  // longer side.
  for (const Seam& s : charts.seams) {
    const Eigen::Vector2f a1 = to_pixels(s.a1, w, h), b1 = to_pixels(s.b1, w, h);
    const Eigen::Vector2f a2 = to_pixels(s.a2, w, h), b2 = to_pixels(s.b2, w, h);
    const float length = std::max((b1 - a1).norm(), (b2 - a2).norm());
    const int samples = std::min(1 << 16, std::max(2, static_cast<int>(std::ceil(2.f * length)) + 1));
    for (int k = 0; k < samples; ++k) {
      const float f = static_cast<float>(k) / static_cast<float>(samples - 1);
      auto texel = [&](const Eigen::Vector2f& a, const Eigen::Vector2f& b) -> long {
        const Eigen::Vector2f p = a + f * (b - a);
        const int x = static_cast<int>(std::floor(p.x())), y = static_cast<int>(std::floor(p.y()));
        if (x < 0 || y < 0 || x >= w || y >= h) return -1;
        return static_cast<long>(y) * w + x;
      };
      const long t1 = texel(a1, b1), t2 = texel(a2, b2);
      if (t1 < 0 || t2 < 0 || t1 == t2 || chart[t1] < 0 || chart[t2] < 0) continue;
      if (painted[t1] && painted[t2]) continue;
      const int i = node_at(t1), j = node_at(t2);
      if (!painted[t1]) edges.emplace_back(i, j);
      if (!painted[t2]) edges.emplace_back(j, i);
    }
  }
  build_csr(level0, edges);

  // Free texels with no path to a painted one (a chart no view saw, not joined by a seam to a
  // painted one) stay out: there is nothing to continue.
  const int n0 = static_cast<int>(level0.fixed.size());
  std::vector<std::uint8_t> reached(n0, 0);
  std::vector<int> queue;
  for (int i = 0; i < n0; ++i) {
    if (level0.fixed[i]) continue;
    for (int k = level0.offset[i]; k < level0.offset[i + 1] && !reached[i]; ++k)
      if (level0.fixed[level0.neighbour[k]]) reached[i] = 1, queue.push_back(i);
  }
  for (std::size_t q = 0; q < queue.size(); ++q)
    for (int k = level0.offset[queue[q]]; k < level0.offset[queue[q] + 1]; ++k) {
      const int j = level0.neighbour[k];
      if (!level0.fixed[j] && !reached[j]) reached[j] = 1, queue.push_back(j);
    }
  SurfaceFillStats local;
  // No reached node has an unreached one as a neighbour (the search above would have reached it).
  for (int i = 0; i < n0; ++i)
    if (!level0.fixed[i] && !reached[i]) {
      level0.fixed[i] = kUnreached;
      ++local.unreachable_texels;
    } else if (!level0.fixed[i]) {
      ++level0.free_count;
    }

  std::vector<Level> levels;
  levels.push_back(std::move(level0));
  constexpr std::size_t kCoarsest = 256;
  while (levels.back().free_count > kCoarsest && (levels.back().width > 1 || levels.back().height > 1)) {
    Level coarse = coarsen(levels.back(), channels);
    if (coarse.free_count >= levels.back().free_count) break;
    levels.push_back(std::move(coarse));
  }
  local.levels = static_cast<int>(levels.size());

  // Coarsest level: start from the mean fixed colour, sweep until settled.
  {
    Level& top = levels.back();
    std::vector<double> mean(channels, 0.0);
    std::size_t count = 0;
    for (std::size_t i = 0; i < top.fixed.size(); ++i)
      if (top.fixed[i] == 1) {
        ++count;
        for (int ch = 0; ch < channels; ++ch) mean[ch] += top.value[i * channels + ch];
      }
    for (std::size_t i = 0; i < top.fixed.size(); ++i)
      if (!top.fixed[i] && count > 0)
        for (int ch = 0; ch < channels; ++ch) top.value[i * channels + ch] = static_cast<float>(mean[ch] / count);
    for (int round = 0; round < 40 && relax(top, channels, 50, threads) > 1e-4f; ++round) {
    }
  }
  // Finer levels: prolong (each free node starts from its block's value), then sweep; the
  // coarser the level, the more sweeps (they are cheap there and carry the low frequencies).
  for (int l = static_cast<int>(levels.size()) - 2; l >= 0; --l) {
    Level& fine = levels[l];
    const Level& coarse = levels[l + 1];
    for (std::size_t i = 0; i < fine.fixed.size(); ++i)
      if (!fine.fixed[i] && fine.parent[i] >= 0)
        for (int ch = 0; ch < channels; ++ch)
          fine.value[i * channels + ch] = coarse.value[fine.parent[i] * channels + ch];
    relax(fine, channels, std::min(128, 16 << std::min(l, 3)), threads);
  }

  std::vector<std::uint8_t> filled(static_cast<std::size_t>(w) * h, 0);
  const Level& base = levels.front();
  for (std::size_t i = 0; i < base.fixed.size(); ++i) {
    if (base.fixed[i]) continue;
    const std::size_t t = static_cast<std::size_t>(base.cell[i]);
    for (int ch = 0; ch < channels; ++ch) atlas.data[t * channels + ch] = base.value[i * channels + ch];
    filled[t] = 1;
    ++local.filled_texels;
  }
  local.seconds = seconds_since(start);
  if (stats) *stats = local;
  return filled;
}

void finish_atlas(const Mesh& mesh, Image& atlas, const std::vector<std::uint8_t>& painted, int gutter,
                  std::vector<std::uint8_t>* filled, SurfaceFillStats* stats) {
  std::vector<std::uint8_t> known = painted;
  std::vector<std::uint8_t> mask;
  if (mesh.has_uvs()) {
    mask = fill_from_surface(mesh, atlas, painted, 0, stats);
    for (std::size_t i = 0; i < known.size(); ++i) known[i] = known[i] || mask[i];
  } else {
    mask.assign(painted.size(), 0);
  }
  fill_and_pad_atlas(atlas, known, gutter);
  if (filled) *filled = std::move(mask);
}

Image fill_mask_image(const std::vector<std::uint8_t>& filled, int width, int height) {
  if (filled.size() != static_cast<std::size_t>(width) * height)
    fail("surface fill: the mask does not match the size");
  Image out(width, height, 1);
  for (std::size_t i = 0; i < filled.size(); ++i) out.data[i] = filled[i] ? 1.f : 0.f;
  return out;
}

}  // namespace texture
