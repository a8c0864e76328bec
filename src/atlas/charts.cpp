#include "atlas/charts.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <queue>
#include <unordered_map>

#include "core/error.h"

namespace texture::atlas {

Surface build_surface(const Mesh& mesh) {
  const int nf = static_cast<int>(mesh.faces.size());
  const int nv = static_cast<int>(mesh.positions.size());
  Surface s;
  s.mesh = &mesh;
  s.normals.assign(nf, Eigen::Vector3d::Zero());
  s.areas.assign(nf, 0.0);
  s.usable.assign(nf, 0);
  s.neighbor.assign(nf, {-1, -1, -1});
  s.neighbor_edge.assign(nf, {-1, -1, -1});
  s.corner_angles.assign(nf, {0.0, 0.0, 0.0});
  s.vertex_faces.assign(nv, 0);
  for (int f = 0; f < nf; ++f) {
    const Eigen::Vector3i& t = mesh.faces[f];
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || t[k] >= nv) fail("unwrap: face " + std::to_string(f) + " has a vertex index out of range");
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
    const Eigen::Vector3d a = mesh.positions[t[0]].cast<double>(), b = mesh.positions[t[1]].cast<double>(),
                          c = mesh.positions[t[2]].cast<double>();
    const Eigen::Vector3d n = (b - a).cross(c - a);
    const double len = n.norm();
    if (!std::isfinite(len)) fail("unwrap: face " + std::to_string(f) + " has a non-finite vertex");
    if (!(len > 0)) continue;
    s.normals[f] = n / len;
    s.areas[f] = 0.5 * len;
    s.usable[f] = 1;
    const Eigen::Vector3d p[3] = {a, b, c};
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d u = p[(k + 1) % 3] - p[k], v = p[(k + 2) % 3] - p[k];
      s.corner_angles[f][k] = std::atan2(u.cross(v).norm(), u.dot(v));
      ++s.vertex_faces[t[k]];
    }
  }
  // Edges as sorted records (undirected key, directed flag, face, edge): a sort groups the
  // faces of each edge without a hash map, and keeps the result independent of memory layout.
  struct EdgeRecord {
    std::uint64_t key;
    int face;
    int edge;
    bool forward;  // v_k < v_k+1
  };
  std::vector<EdgeRecord> edges;
  edges.reserve(3 * static_cast<size_t>(nf));
  for (int f = 0; f < nf; ++f) {
    if (!s.usable[f]) continue;
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.faces[f][k], b = mesh.faces[f][(k + 1) % 3];
      const std::uint64_t lo = std::min(a, b), hi = std::max(a, b);
      edges.push_back({(lo << 32) | hi, f, k, a < b});
    }
  }
  std::sort(edges.begin(), edges.end(), [](const EdgeRecord& x, const EdgeRecord& y) {
    return x.key != y.key ? x.key < y.key : (x.face != y.face ? x.face < y.face : x.edge < y.edge);
  });
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j].key == edges[i].key) ++j;
    // Manifold and consistently oriented: exactly two faces traversing the edge in opposite
    // directions. Everything else is cut (non-manifold edges are split into borders).
    if (j - i == 2 && edges[i].forward != edges[i + 1].forward && edges[i].face != edges[i + 1].face) {
      const EdgeRecord &x = edges[i], &y = edges[i + 1];
      s.neighbor[x.face][x.edge] = y.face;
      s.neighbor_edge[x.face][x.edge] = static_cast<signed char>(y.edge);
      s.neighbor[y.face][y.edge] = x.face;
      s.neighbor_edge[y.face][y.edge] = static_cast<signed char>(x.edge);
    }
    i = j;
  }
  return s;
}

LocalIndex::LocalIndex(const Surface& surface, const std::vector<int>& faces) : faces_(faces) {
  static thread_local std::vector<int> slots;
  static thread_local bool in_use = false;
  if (in_use) fail("unwrap: LocalIndex is not reentrant");
  in_use = true;
  if (slots.size() < surface.normals.size()) slots.assign(surface.normals.size(), -1);
  slots_ = &slots;
  for (size_t i = 0; i < faces.size(); ++i) slots[faces[i]] = static_cast<int>(i);
  in_use_ = &in_use;
}

LocalIndex::~LocalIndex() {
  for (int f : faces_) (*slots_)[f] = -1;
  *in_use_ = false;
}

namespace {

struct Candidate {
  double cost;
  int local;  // index into `faces`
  bool operator<(const Candidate& o) const {  // std::priority_queue pops the largest
    return cost != o.cost ? cost > o.cost : local > o.local;
  }
};

// Normal deviation plus a compactness term: faces sharing more edges with the chart come
// first, which keeps borders short (the weight is small next to a full normal deviation).
constexpr double kCompactnessWeight = 0.25;

}  // namespace

std::vector<int> grow_charts(const Surface& surface, const std::vector<int>& faces, double max_angle_rad,
                             int* chart_count) {
  const int n = static_cast<int>(faces.size());
  const size_t total = surface.normals.size();
  // Local numbering of the subset: dense for the whole mesh, hashed for small splits.
  const bool dense = static_cast<size_t>(n) * 4 > total;
  std::vector<int> dense_local;
  std::unordered_map<int, int> sparse_local;
  if (dense) {
    dense_local.assign(total, -1);
    for (int i = 0; i < n; ++i) dense_local[faces[i]] = i;
  } else {
    sparse_local.reserve(2 * static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) sparse_local.emplace(faces[i], i);
  }
  auto local_of = [&](int face) -> int {
    if (face < 0) return -1;
    if (dense) return dense_local[face];
    auto it = sparse_local.find(face);
    return it == sparse_local.end() ? -1 : it->second;
  };

  const double cos_limit = std::cos(max_angle_rad);
  std::vector<int> chart(n, -1);
  int charts = 0;
  // Per chart: surface angle and face count gathered around each of its vertices.
  std::unordered_map<int, std::pair<double, int>> fan;
  const auto& mesh_faces = surface.mesh->faces;
  constexpr double kFullTurn = 2 * 3.14159265358979323846;
  constexpr double kFanMargin = 0.35;  // radians short of a full turn
  auto fan_ok = [&](int local) {
    const int f = faces[local];
    for (int k = 0; k < 3; ++k) {
      const int v = mesh_faces[f][k];
      const auto it = fan.find(v);
      const double sum = (it == fan.end() ? 0.0 : it->second.first) + surface.corner_angles[f][k];
      const int count = (it == fan.end() ? 0 : it->second.second) + 1;
      if (count < surface.vertex_faces[v] && sum > kFullTurn - kFanMargin) return false;
    }
    return true;
  };
  for (int seed = 0; seed < n; ++seed) {
    if (chart[seed] >= 0) continue;
    const int id = charts++;
    fan.clear();
    Eigen::Vector3d normal_sum = Eigen::Vector3d::Zero();
    std::priority_queue<Candidate> queue;
    auto shared_edges = [&](int local) {
      const int f = faces[local];
      int shared = 0;
      for (int k = 0; k < 3; ++k) {
        const int g = local_of(surface.neighbor[f][k]);
        if (g >= 0 && chart[g] == id) ++shared;
      }
      return shared;
    };
    auto cost_of = [&](int local) {
      const Eigen::Vector3d mean = normal_sum.normalized();
      const double deviation = 1.0 - surface.normals[faces[local]].dot(mean);
      return deviation + kCompactnessWeight * (1.0 - shared_edges(local) / 3.0);
    };
    auto add = [&](int local) {
      chart[local] = id;
      const int f = faces[local];
      for (int k = 0; k < 3; ++k) {
        auto& entry = fan[mesh_faces[f][k]];
        entry.first += surface.corner_angles[f][k];
        ++entry.second;
      }
      normal_sum += surface.areas[f] * surface.normals[f];
      for (int k = 0; k < 3; ++k) {
        const int g = local_of(surface.neighbor[f][k]);
        if (g < 0 || chart[g] >= 0) continue;
        queue.push({cost_of(g), g});
      }
    };
    add(seed);
    while (!queue.empty()) {
      const Candidate c = queue.top();
      queue.pop();
      if (chart[c.local] >= 0) continue;
      // The chart's mean normal moved since this face was queued: re-rank it if it got worse.
      const double now = cost_of(c.local);
      if (now > c.cost + 1e-12) {
        queue.push({now, c.local});
        continue;
      }
      const Eigen::Vector3d mean = normal_sum.normalized();
      if (surface.normals[faces[c.local]].dot(mean) < cos_limit || !fan_ok(c.local)) continue;
      add(c.local);
    }
  }
  if (chart_count) *chart_count = charts;
  return chart;
}

namespace {

Eigen::Vector3d centroid(const Surface& s, int f) {
  const auto& t = s.mesh->faces[f];
  return (s.mesh->positions[t[0]] + s.mesh->positions[t[1]] + s.mesh->positions[t[2]]).cast<double>() / 3.0;
}

}  // namespace

std::vector<int> split_in_two(const Surface& surface, const std::vector<int>& faces, SplitSeeds seeds) {
  const int n = static_cast<int>(faces.size());
  const LocalIndex local(surface, faces);
  std::vector<Eigen::Vector3d> centre(n);
  for (int i = 0; i < n; ++i) centre[i] = centroid(surface, faces[i]);
  // Multi-source Dijkstra over face adjacency inside the subset; label = nearest source.
  auto grow = [&](const std::vector<int>& sources, std::vector<int>* label, int* farthest) {
    std::vector<double> dist(n, INFINITY);
    label->assign(n, static_cast<int>(sources.size()));
    using Item = std::pair<double, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
    for (size_t k = 0; k < sources.size(); ++k) {
      dist[sources[k]] = 0;
      (*label)[sources[k]] = static_cast<int>(k);
      queue.push({0.0, sources[k]});
    }
    double far = -1;
    *farthest = sources[0];
    while (!queue.empty()) {
      const auto [d, i] = queue.top();
      queue.pop();
      if (d > dist[i]) continue;
      if (d > far) far = d, *farthest = i;
      for (int k = 0; k < 3; ++k) {
        const int j = local(surface.neighbor[faces[i]][k]);
        if (j < 0) continue;
        const double nd = d + (centre[j] - centre[i]).norm();
        if (nd < dist[j]) {
          dist[j] = nd;
          (*label)[j] = (*label)[i];
          queue.push({nd, j});
        }
      }
    }
  };
  std::vector<int> label;
  int a = 0, b = 0;
  if (seeds == SplitSeeds::extent) {
    // The two faces farthest apart along the longest side of the centroids' bounding box.
    Eigen::Vector3d lo = centre[0], hi = centre[0];
    for (const auto& c : centre) lo = lo.cwiseMin(c), hi = hi.cwiseMax(c);
    int axis = 0;
    (hi - lo).maxCoeff(&axis);
    for (int i = 1; i < n; ++i) {
      if (centre[i][axis] < centre[a][axis]) a = i;
      if (centre[i][axis] > centre[b][axis]) b = i;
    }
  } else {
    grow({0}, &label, &a);
    grow({a}, &label, &b);
  }
  if (a == b) {  // a single face, or nothing reachable: hand back "all one part"
    std::vector<int> out(n, 0);
    return out;
  }
  grow({a, b}, &label, &a);
  return label;
}

}  // namespace texture::atlas
