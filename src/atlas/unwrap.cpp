#include "atlas/unwrap.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <exception>
#include <cmath>
#include <numeric>
#include <thread>
#include <unordered_map>

#include "atlas/atlas_stats.h"
#include "atlas/charts.h"
#include "atlas/lscm.h"
#include "atlas/pack.h"
#include "core/error.h"
#include "core/stopwatch.h"

namespace texture {

namespace {

using atlas::ChartMesh;
using atlas::Surface;

constexpr double kPi = 3.14159265358979323846;

// A flattened chart: its faces (mesh indices), each corner's chart vertex, the 2D points.
struct FlatChart {
  std::vector<int> faces;
  std::vector<Eigen::Vector3i> triangles;  // chart vertex per corner
  std::vector<Eigen::Vector2d> uv;
};

int find_root(std::vector<int>& parent, int i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

// Runs fn(i) for i in [0, count) on `threads` threads; each call must write only its own
// slots, so the result does not depend on the thread count or scheduling. The first exception
// is rethrown once every thread has stopped.
template <typename Fn>
void parallel_each(int count, int threads, const Fn& fn) {
  threads = std::max(1, std::min(threads, count));
  std::atomic<int> next{0};
  std::vector<std::exception_ptr> errors(threads);
  auto work = [&](int worker) {
    try {
      for (int i; (i = next.fetch_add(1)) < count;) fn(i);
    } catch (...) {
      errors[worker] = std::current_exception();
      next = count;  // the others stop after their current item
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work, t);
  work(0);
  for (auto& t : pool) t.join();
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}

// The chart as its own mesh: corners are merged only across edges the chart's faces share,
// so non-manifold vertices and vertices where the chart touches itself are split.
ChartMesh chart_mesh(const Surface& surface, const std::vector<int>& faces, std::vector<Eigen::Vector3i>* tris) {
  const int n = static_cast<int>(faces.size());
  atlas::LocalIndex local(surface, faces);
  std::vector<int> parent(3 * static_cast<size_t>(n));
  std::iota(parent.begin(), parent.end(), 0);
  auto unite = [&](int a, int b) {
    a = find_root(parent, a), b = find_root(parent, b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  };
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      const int j = local(surface.neighbor[faces[i]][k]);
      if (j < 0) continue;
      const int l = surface.neighbor_edge[faces[i]][k];
      // Edge k of i runs v_k -> v_k+1; edge l of j runs the other way.
      unite(3 * i + k, 3 * j + (l + 1) % 3);
      unite(3 * i + (k + 1) % 3, 3 * j + l);
    }
  ChartMesh m;
  std::vector<int> vertex_of_root(parent.size(), -1);
  tris->assign(n, Eigen::Vector3i::Zero());
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      const int r = find_root(parent, 3 * i + k);
      if (vertex_of_root[r] < 0) {
        vertex_of_root[r] = static_cast<int>(m.positions.size());
        m.positions.push_back(surface.mesh->positions[surface.mesh->faces[faces[i]][k]].cast<double>());
      }
      (*tris)[i][k] = vertex_of_root[r];
    }
  m.triangles = *tris;
  return m;
}

// One face on its own, laid out isometrically (always valid).
FlatChart single_face(const Surface& surface, int face) {
  FlatChart c;
  c.faces = {face};
  c.triangles = {Eigen::Vector3i(0, 1, 2)};
  const auto& f = surface.mesh->faces[face];
  const Eigen::Vector3d p0 = surface.mesh->positions[f[0]].cast<double>(),
                        p1 = surface.mesh->positions[f[1]].cast<double>(),
                        p2 = surface.mesh->positions[f[2]].cast<double>();
  const Eigen::Vector3d e1 = p1 - p0, e2 = p2 - p0;
  const Eigen::Vector3d ax = e1.normalized(), ay = e1.cross(e2).cross(e1).normalized();
  c.uv = {Eigen::Vector2d(0, 0), Eigen::Vector2d(e1.norm(), 0), Eigen::Vector2d(e2.dot(ax), e2.dot(ay))};
  return c;
}

// Flattens a chart; a chart that folds or stretches too much is cut into smaller charts
// (a tighter normal cone) and each is flattened again.
void flatten_or_split(const Surface& surface, const std::vector<int>& faces, const UnwrapOptions& options,
                      std::vector<FlatChart>* out) {
  if (faces.size() == 1) {
    out->push_back(single_face(surface, faces[0]));
    return;
  }
  FlatChart chart;
  const ChartMesh m = chart_mesh(surface, faces, &chart.triangles);
  bool has_border = false;
  const double curvature = atlas::interior_total_curvature(m, &has_border);
  if (has_border && curvature <= options.max_chart_curvature && atlas::lscm_flatten(m, &chart.uv)) {
    const atlas::ChartDistortion d = atlas::measure_chart(m, chart.uv);
    const bool crossing = atlas::border_self_intersects(m, chart.uv);
    if (d.flipped == 0 && d.stretch_l2 <= options.max_chart_stretch && !crossing) {
      if (d.orientation < 0)  // mirrored as a whole: mirror back so every chart faces up
        for (auto& p : chart.uv) p.x() = -p.x();
      chart.faces = faces;
      out->push_back(std::move(chart));
      return;
    }
  }
  // Cut in two compact halves and flatten each again (a half of a failing chart is closer
  // to developable, and two halves cost one seam rather than a fragmented region).
  const std::vector<int> label = atlas::split_in_two(surface, faces);
  std::vector<int> parts[3];
  for (size_t i = 0; i < faces.size(); ++i) parts[label[i]].push_back(faces[i]);
  if (parts[0].size() == faces.size()) {  // cannot split (should not happen for 2+ faces)
    for (int f : faces) out->push_back(single_face(surface, f));
    return;
  }
  for (const auto& part : parts)
    if (!part.empty()) flatten_or_split(surface, part, options, out);
}

// Cuts a chart of more than `max_faces` faces into compact halves until every piece is small
// enough (flatten_or_split then treats each piece as a chart of its own).
void cut_to_size(const Surface& surface, std::vector<int> faces, int max_faces, std::vector<std::vector<int>>* out) {
  if (static_cast<int>(faces.size()) <= max_faces) {
    out->push_back(std::move(faces));
    return;
  }
  const std::vector<int> label = atlas::split_in_two(surface, faces, atlas::SplitSeeds::extent);
  std::vector<int> parts[3];
  for (size_t i = 0; i < faces.size(); ++i) parts[label[i]].push_back(faces[i]);
  if (parts[0].size() == faces.size()) {  // one face, or no two seeds: leave it to flatten_or_split
    out->push_back(std::move(faces));
    return;
  }
  for (auto& part : parts)
    if (!part.empty()) cut_to_size(surface, std::move(part), max_faces, out);
}

// Region growing leaves slivers (a face or two that no chart could take because of the
// normal cone or the fan rule). Each becomes part of the neighbouring chart it shares most
// edges with; flatten_or_split then checks the bigger chart like any other.
void absorb_small_charts(const Surface& surface, int min_faces, std::vector<int>* chart_of, int count) {
  if (min_faces <= 1) return;
  std::vector<int> size(count, 0);
  for (int c : *chart_of)
    if (c >= 0) ++size[c];
  const int nf = static_cast<int>(chart_of->size());
  // A few sweeps: a sliver next to another sliver joins once its neighbour has grown.
  for (int sweep = 0; sweep < 4; ++sweep) {
    bool changed = false;
    for (int f = 0; f < nf; ++f) {
      const int c = (*chart_of)[f];
      if (c < 0 || size[c] >= min_faces) continue;
      int best = -1, best_shared = 0;
      for (int k = 0; k < 3; ++k) {
        const int g = surface.neighbor[f][k];
        if (g < 0) continue;
        const int d = (*chart_of)[g];
        if (d < 0 || d == c) continue;
        int shared = 0;
        for (int j = 0; j < 3; ++j) shared += surface.neighbor[f][j] >= 0 && (*chart_of)[surface.neighbor[f][j]] == d;
        if (shared > best_shared || (shared == best_shared && best >= 0 && size[d] > size[best]))
          best = d, best_shared = shared;
      }
      if (best < 0) continue;
      (*chart_of)[f] = best;
      --size[c];
      ++size[best];
      changed = true;
    }
    if (!changed) break;
  }
}

void check_options(const UnwrapOptions& o) {
  if (o.resolution < 8 || o.resolution > 16384) fail("unwrap: resolution must be in [8, 16384]");
  if (o.gutter < 0 || o.gutter > o.resolution / 8) fail("unwrap: gutter must be in [0, resolution / 8]");
  if (!(o.max_normal_deviation_deg > 0 && o.max_normal_deviation_deg < 180))
    fail("unwrap: max_normal_deviation_deg must be in (0, 180)");
  if (!(o.max_chart_curvature > 0)) fail("unwrap: max_chart_curvature must be positive");
  if (!(o.max_chart_stretch >= 1)) fail("unwrap: max_chart_stretch must be at least 1");
  if (o.threads < 0) fail("unwrap: threads must not be negative");
  if (o.max_chart_faces < 1) fail("unwrap: max_chart_faces must be positive");
}

}  // namespace

UnwrapStats unwrap(Mesh& mesh, const UnwrapOptions& options) {
  const auto start = SteadyClock::now();
  check_options(options);
  if (mesh.faces.empty()) fail("unwrap: mesh has no faces");
  const Surface surface = atlas::build_surface(mesh);
  const int nf = static_cast<int>(mesh.faces.size());

  std::vector<int> usable;
  for (int f = 0; f < nf; ++f)
    if (surface.usable[f]) usable.push_back(f);
  const double angle = options.max_normal_deviation_deg * kPi / 180.0;
  int count = 0;
  std::vector<int> label = atlas::grow_charts(surface, usable, angle, &count);
  std::vector<int> chart_of(nf, -1);
  for (size_t i = 0; i < usable.size(); ++i) chart_of[usable[i]] = label[i];
  absorb_small_charts(surface, options.min_chart_faces, &chart_of, count);
  std::vector<std::vector<int>> initial(count);
  for (int f : usable) initial[chart_of[f]].push_back(f);
  initial.erase(std::remove_if(initial.begin(), initial.end(), [](const auto& c) { return c.empty(); }),
                initial.end());
  count = static_cast<int>(initial.size());

  // Charts are cut to size and flattened independently, each worker writing only its own
  // slots. Big charts go first, so that the last one to finish is a small one.
  int threads = options.threads > 0 ? options.threads : static_cast<int>(std::thread::hardware_concurrency());
  auto largest_first = [](const std::vector<std::vector<int>>& lists) {
    std::vector<int> order(lists.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return lists[a].size() > lists[b].size(); });
    return order;
  };
  std::vector<std::vector<std::vector<int>>> cut(count);
  {
    const std::vector<int> order = largest_first(initial);
    parallel_each(count, threads, [&](int i) {
      const int c = order[i];
      cut_to_size(surface, std::move(initial[c]), options.max_chart_faces, &cut[c]);
    });
  }
  std::vector<std::vector<int>> pieces;
  for (auto& list : cut)
    for (auto& piece : list) pieces.push_back(std::move(piece));
  std::vector<std::vector<FlatChart>> flat(pieces.size());
  {
    const std::vector<int> order = largest_first(pieces);
    parallel_each(static_cast<int>(pieces.size()), threads, [&](int i) {
      const int c = order[i];
      flatten_or_split(surface, pieces[c], options, &flat[c]);
    });
  }

  std::vector<FlatChart> charts;
  for (auto& list : flat)
    for (auto& c : list) charts.push_back(std::move(c));

  // Common density: scale each chart so its 2D area equals its 3D area.
  std::vector<atlas::PackChart> pack(charts.size());
  for (size_t c = 0; c < charts.size(); ++c) {
    double a2 = 0, a3 = 0;
    for (size_t i = 0; i < charts[c].faces.size(); ++i) {
      const auto& t = charts[c].triangles[i];
      const Eigen::Vector2d e1 = charts[c].uv[t[1]] - charts[c].uv[t[0]], e2 = charts[c].uv[t[2]] - charts[c].uv[t[0]];
      a2 += 0.5 * std::abs(e1.x() * e2.y() - e1.y() * e2.x());
      a3 += surface.areas[charts[c].faces[i]];
    }
    const double s = a2 > 0 ? std::sqrt(a3 / a2) : 1.0;
    pack[c].points = charts[c].uv;
    for (auto& p : pack[c].points) p *= s;
    pack[c].triangles = charts[c].triangles;
  }
  atlas::pack_charts(pack, options.resolution, options.gutter);

  mesh.uvs.clear();
  mesh.uv_faces.assign(nf, Eigen::Vector3i(-1, -1, -1));
  std::vector<int> uv_of_position(mesh.positions.size(), -1);
  for (size_t c = 0; c < charts.size(); ++c) {
    const int base = static_cast<int>(mesh.uvs.size());
    for (const auto& p : pack[c].points) mesh.uvs.push_back(p.cast<float>());
    for (size_t i = 0; i < charts[c].faces.size(); ++i) {
      const int f = charts[c].faces[i];
      mesh.uv_faces[f] = charts[c].triangles[i].array() + base;
      for (int k = 0; k < 3; ++k)
        if (uv_of_position[mesh.faces[f][k]] < 0) uv_of_position[mesh.faces[f][k]] = mesh.uv_faces[f][k];
    }
  }
  // Degenerate faces (repeated vertices, zero area) cover no texel: all three corners go to
  // one UV point, a chart vertex of one of their positions when there is one.
  int fallback = -1;
  for (int f = 0; f < nf; ++f) {
    if (surface.usable[f]) continue;
    int uv = -1;
    for (int k = 0; k < 3 && uv < 0; ++k) uv = uv_of_position[mesh.faces[f][k]];
    if (uv < 0) {
      if (fallback < 0) {
        fallback = static_cast<int>(mesh.uvs.size());
        mesh.uvs.emplace_back(0.f, 0.f);
      }
      uv = fallback;
    }
    mesh.uv_faces[f] = Eigen::Vector3i(uv, uv, uv);
  }

  UnwrapStats stats = atlas::measure_atlas(mesh, options.resolution);
  stats.seconds = seconds_since(start);
  return stats;
}

UnwrapStats ensure_uvs(Mesh& mesh, const UnwrapOptions& options, bool reunwrap, bool* kept) {
  const bool keep = mesh.has_uvs() && !reunwrap;
  if (kept) *kept = keep;
  if (!keep) return unwrap(mesh, options);
  check_options(options);
  const auto start = SteadyClock::now();
  UnwrapStats stats = atlas::measure_atlas(mesh, options.resolution);
  stats.seconds = seconds_since(start);
  return stats;
}

}  // namespace texture
