#include "paint/vertex_colors.h"

#include <algorithm>
#include <array>
#include <tuple>
#include <unordered_map>
#include <cmath>
#include <string>

#include "core/error.h"
#include "render/parallel.h"

namespace texture {

ColorTarget parse_color_target(const std::string& name) {
  if (name == "atlas") return ColorTarget::atlas;
  if (name == "vertex") return ColorTarget::vertex;
  fail("--colors " + name + ": expected atlas or vertex");
}

void require_solver_for_target(const ProjectionConfig& config) {
  if (parse_color_target(config.target) == ColorTarget::vertex && config.solver != "direct")
    fail("--colors vertex fits the vertex colours with the direct solver; --solver " + config.solver +
         " fits an atlas");
}

const char* color_target_name(ColorTarget target) { return target == ColorTarget::vertex ? "vertex" : "atlas"; }

Image vertex_color_image(std::size_t vertices, int channels, const std::array<float, 3>& fill) {
  const int width = std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(vertices)))));
  const int height = std::max(1, static_cast<int>((vertices + width - 1) / width));
  Image image(width, height, channels);
  for (std::size_t i = 0; i < image.data.size(); ++i) image.data[i] = fill[i % channels % 3];
  return image;
}

Image vertex_color_image(const Mesh& mesh) {
  if (!mesh.has_colors()) fail("the mesh has no vertex colours");
  Image image = vertex_color_image(mesh.positions.size(), 3, {0.f, 0.f, 0.f});
  for (std::size_t i = 0; i < mesh.positions.size(); ++i)
    for (int c = 0; c < 3; ++c) image.data[i * 3 + c] = mesh.colors[i][c];
  return image;
}

void require_vertex_image(const Image& colors, const Mesh& mesh, const char* what) {
  if (static_cast<std::size_t>(colors.width) * colors.height < mesh.positions.size())
    fail(std::string(what) + " holds " + std::to_string(static_cast<std::size_t>(colors.width) * colors.height) +
         " vertex colours, the mesh has " + std::to_string(mesh.positions.size()) + " vertices");
}

namespace {

// One level of the fill's graph: the unknown nodes (vertices, or clusters of them), their
// weighted edges to each other (CSR) and what their edges to painted vertices hold fixed:
// node i solves x_i = (sum_j w_ij x_j + fixed_sum_i) / (sum_j w_ij + fixed_weight_i).
struct FillLevel {
  std::vector<std::size_t> start;
  std::vector<std::int32_t> neighbour;
  std::vector<float> weight;
  std::vector<double> fixed_weight;
  std::vector<std::array<double, 4>> fixed_sum;
  std::vector<std::int32_t> parent;  // node of the next coarser level
  std::vector<Eigen::Vector3f> position;
  std::size_t size() const { return fixed_weight.size(); }
};

// CSR from (a, b, w) triples with a != b, merged per pair.
void set_edges(FillLevel& level, std::vector<std::tuple<std::int32_t, std::int32_t, float>>& edges) {
  std::sort(edges.begin(), edges.end(), [](const auto& x, const auto& y) {
    return std::get<0>(x) != std::get<0>(y) ? std::get<0>(x) < std::get<0>(y) : std::get<1>(x) < std::get<1>(y);
  });
  const std::size_t n = level.size();
  level.start.assign(n + 1, 0);
  level.neighbour.clear();
  level.weight.clear();
  for (std::size_t e = 0; e < edges.size(); ++e) {
    const auto [a, b, w] = edges[e];
    if (e > 0 && std::get<0>(edges[e - 1]) == a && std::get<1>(edges[e - 1]) == b) {
      level.weight.back() += w;
      continue;
    }
    level.neighbour.push_back(b);
    level.weight.push_back(w);
    ++level.start[static_cast<std::size_t>(a) + 1];
  }
  for (std::size_t i = 0; i < n; ++i) level.start[i + 1] += level.start[i];
}

// The next level: nodes clustered by a grid of `cell` over their positions (2x coarser each
// level), edges and fixed terms summed over the clusters' members.
FillLevel coarsen(FillLevel& fine, float cell) {
  FillLevel coarse;
  std::unordered_map<std::uint64_t, std::int32_t> cluster_of;
  fine.parent.resize(fine.size());
  for (std::size_t i = 0; i < fine.size(); ++i) {
    const Eigen::Vector3f& p = fine.position[i];
    std::uint64_t key = 0;
    for (int c = 0; c < 3; ++c)
      key = key * 2097152u + static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(p[c] / cell)) & 2097151);
    const auto [it, inserted] = cluster_of.emplace(key, static_cast<std::int32_t>(coarse.size()));
    if (inserted) {
      coarse.fixed_weight.push_back(0.0);
      coarse.fixed_sum.push_back({0, 0, 0, 0});
      coarse.position.push_back(Eigen::Vector3f::Zero());
    }
    const std::int32_t c = it->second;
    fine.parent[i] = c;
    coarse.fixed_weight[c] += fine.fixed_weight[i];
    for (int ch = 0; ch < 4; ++ch) coarse.fixed_sum[c][ch] += fine.fixed_sum[i][ch];
    coarse.position[c] = p;  // any member's position places the cluster in its cell
  }
  std::vector<std::tuple<std::int32_t, std::int32_t, float>> edges;
  for (std::size_t i = 0; i < fine.size(); ++i)
    for (std::size_t e = fine.start[i]; e < fine.start[i + 1]; ++e) {
      const std::int32_t a = fine.parent[i], b = fine.parent[static_cast<std::size_t>(fine.neighbour[e])];
      if (a != b) edges.emplace_back(a, b, fine.weight[e]);
    }
  set_edges(coarse, edges);
  return coarse;
}

// Jacobi sweeps until no value moves by `tolerance` or `max_sweeps`; rows split over the cores.
void relax(const FillLevel& level, std::vector<std::array<float, 4>>& x, int channels, int max_sweeps,
           float tolerance) {
  std::vector<std::array<float, 4>> next(x.size());
  const std::size_t n = level.size();
  const int chunks = n < 8192 ? 1 : 32;
  std::vector<float> change(static_cast<std::size_t>(chunks));
  for (int sweep = 0; sweep < max_sweeps; ++sweep) {
    render_detail::parallel_for(chunks, 0, [&](int chunk) {
      float moved = 0.f;
      for (std::size_t i = n * chunk / chunks; i < n * (chunk + 1) / chunks; ++i) {
        double sum[4] = {level.fixed_sum[i][0], level.fixed_sum[i][1], level.fixed_sum[i][2], level.fixed_sum[i][3]};
        double total = level.fixed_weight[i];
        for (std::size_t e = level.start[i]; e < level.start[i + 1]; ++e) {
          const auto& xj = x[static_cast<std::size_t>(level.neighbour[e])];
          for (int c = 0; c < channels; ++c) sum[c] += level.weight[e] * xj[c];
          total += level.weight[e];
        }
        for (int c = 0; c < channels; ++c) {
          next[i][c] = total > 0 ? static_cast<float>(sum[c] / total) : x[i][c];
          moved = std::max(moved, std::fabs(next[i][c] - x[i][c]));
        }
      }
      change[static_cast<std::size_t>(chunk)] = moved;
    });
    x.swap(next);
    if (*std::max_element(change.begin(), change.end()) < tolerance) break;
  }
}

}  // namespace

std::vector<std::uint8_t> fill_vertices_from_surface(const Mesh& mesh, Image& colors,
                                                     const std::vector<std::uint8_t>& painted) {
  const std::size_t n = mesh.positions.size();
  require_vertex_image(colors, mesh, "the vertex colours");
  if (painted.size() < n) fail("surface fill: the painted flags do not match the mesh's vertices");
  const int channels = std::min(colors.channels, 4);
  // The unknowns: unpainted vertices joined to a painted one through unpainted ones (the others
  // keep their colour), found breadth-first over the edges.
  std::vector<std::vector<std::int32_t>> adjacent(n);
  for (const auto& f : mesh.faces)
    for (int k = 0; k < 3; ++k)
      adjacent[static_cast<std::size_t>(f[k])].push_back(f[(k + 1) % 3]),
          adjacent[static_cast<std::size_t>(f[(k + 1) % 3])].push_back(f[k]);
  std::vector<std::int32_t> node(n, -1), frontier;
  std::vector<std::uint8_t> filled(n, 0);
  std::vector<std::int32_t> vertex_of;
  for (std::size_t i = 0; i < n; ++i)
    if (painted[i]) frontier.push_back(static_cast<std::int32_t>(i));
  for (std::size_t q = 0; q < frontier.size(); ++q)
    for (const std::int32_t u : adjacent[static_cast<std::size_t>(frontier[q])])
      if (!painted[u] && node[u] < 0) {
        node[u] = static_cast<std::int32_t>(vertex_of.size());
        vertex_of.push_back(u);
        filled[u] = 1;
        frontier.push_back(u);
      }
  if (vertex_of.empty()) return filled;

  // The finest level: an edge (once per face side) weighs 1; edges to painted vertices are fixed terms.
  FillLevel fine;
  fine.fixed_weight.assign(vertex_of.size(), 0.0);
  fine.fixed_sum.assign(vertex_of.size(), {0, 0, 0, 0});
  fine.position.resize(vertex_of.size());
  std::vector<std::tuple<std::int32_t, std::int32_t, float>> edges;
  double edge_length = 0;
  std::size_t edge_count = 0;
  for (std::size_t j = 0; j < vertex_of.size(); ++j) {
    const auto v = static_cast<std::size_t>(vertex_of[j]);
    fine.position[j] = mesh.positions[v];
    for (const std::int32_t u : adjacent[v]) {
      edge_length += (mesh.positions[v] - mesh.positions[static_cast<std::size_t>(u)]).norm();
      ++edge_count;
      if (node[u] >= 0) {
        edges.emplace_back(static_cast<std::int32_t>(j), node[u], 1.f);
      } else if (painted[u]) {
        fine.fixed_weight[j] += 1.0;
        for (int c = 0; c < channels; ++c)
          fine.fixed_sum[j][c] += colors.data[static_cast<std::size_t>(u) * colors.channels + c];
      }
    }
  }
  adjacent = {};
  set_edges(fine, edges);
  // Coarse to fine (cascadic multigrid, as the atlas's fill): the coarsest level is swept until it
  // settles, each finer one starts from its clusters' answer, so a large hole costs a few sweeps
  // per level instead of the thousands plain sweeps need to carry colour across it.
  std::vector<FillLevel> levels;
  levels.push_back(std::move(fine));
  float cell = static_cast<float>(2.0 * edge_length / std::max<std::size_t>(1, edge_count));
  while (levels.back().size() > 256 && levels.size() < 24) {
    FillLevel next = coarsen(levels.back(), cell);
    if (next.size() * 10 > levels.back().size() * 9) break;  // no longer shrinking
    levels.push_back(std::move(next));
    cell *= 2.f;
  }
  constexpr float kTolerance = 0.001f / 255.f;  // 1/1000 of an 8-bit step
  std::vector<std::array<float, 4>> x(levels.back().size(), {0, 0, 0, 0});
  for (std::size_t i = 0; i < x.size(); ++i)  // start: the mean of the fixed colours around each node
    for (int c = 0; c < channels; ++c)
      x[i][c] = levels.back().fixed_weight[i] > 0
                    ? static_cast<float>(levels.back().fixed_sum[i][c] / levels.back().fixed_weight[i])
                    : 0.5f;
  relax(levels.back(), x, channels, 4000, kTolerance);
  for (std::size_t l = levels.size() - 1; l-- > 0;) {
    std::vector<std::array<float, 4>> finer(levels[l].size());
    for (std::size_t i = 0; i < finer.size(); ++i) finer[i] = x[static_cast<std::size_t>(levels[l].parent[i])];
    x.swap(finer);
    relax(levels[l], x, channels, l == 0 ? 200 : 40, kTolerance);
  }
  for (std::size_t j = 0; j < vertex_of.size(); ++j)
    for (int c = 0; c < channels; ++c)
      colors.data[static_cast<std::size_t>(vertex_of[j]) * colors.channels + c] = x[j][c];
  return filled;
}

std::vector<Eigen::Vector3f> vertex_colors_of(const Image& colors, std::size_t vertices) {
  if (static_cast<std::size_t>(colors.width) * colors.height < vertices || colors.channels < 3)
    fail("vertex colours: the colour image is smaller than the mesh");
  std::vector<Eigen::Vector3f> out(vertices);
  for (std::size_t i = 0; i < vertices; ++i)
    for (int c = 0; c < 3; ++c) out[i][c] = std::clamp(colors.data[i * colors.channels + c], 0.f, 1.f);
  return out;
}

}  // namespace texture
