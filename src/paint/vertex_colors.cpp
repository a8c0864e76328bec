#include "paint/vertex_colors.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.h"

namespace texture {

ColorTarget parse_color_target(const std::string& name) {
  if (name == "atlas") return ColorTarget::atlas;
  if (name == "vertex") return ColorTarget::vertex;
  fail("--colors must be atlas or vertex, got '" + name + "'");
}

const char* color_target_name(ColorTarget target) { return target == ColorTarget::vertex ? "vertex" : "atlas"; }

Image vertex_color_image(std::size_t vertices, int channels, const std::array<float, 3>& fill) {
  const int width = std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(vertices)))));
  const int height = std::max(1, static_cast<int>((vertices + width - 1) / width));
  Image image(width, height, channels);
  for (std::size_t i = 0; i < image.data.size(); ++i) image.data[i] = fill[i % channels % 3];
  return image;
}

void require_vertex_image(const Image& colors, const Mesh& mesh, const char* what) {
  if (static_cast<std::size_t>(colors.width) * colors.height < mesh.positions.size())
    fail(std::string(what) + " holds " + std::to_string(static_cast<std::size_t>(colors.width) * colors.height) +
         " vertex colours, the mesh has " + std::to_string(mesh.positions.size()) + " vertices");
}

std::vector<std::uint8_t> fill_vertices_from_surface(const Mesh& mesh, Image& colors,
                                                     const std::vector<std::uint8_t>& painted) {
  const std::size_t n = mesh.positions.size();
  require_vertex_image(colors, mesh, "the vertex colours");
  if (painted.size() < n) fail("surface fill: the painted flags do not match the mesh's vertices");
  // The edge graph as CSR, an edge once per face that has it (edges of two faces weigh double).
  std::vector<std::size_t> start(n + 1, 0);
  for (const auto& f : mesh.faces)
    for (int k = 0; k < 3; ++k) start[static_cast<std::size_t>(f[k]) + 1] += 2;
  for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
  std::vector<std::int32_t> neighbour(start[n]);
  std::vector<std::size_t> cursor(start.begin(), start.end() - 1);
  for (const auto& f : mesh.faces)
    for (int k = 0; k < 3; ++k) {
      const auto a = static_cast<std::size_t>(f[k]);
      neighbour[cursor[a]++] = f[(k + 1) % 3];
      neighbour[cursor[a]++] = f[(k + 2) % 3];
    }
  const int channels = colors.channels;
  std::vector<std::uint8_t> known(painted.begin(), painted.begin() + static_cast<std::ptrdiff_t>(n));
  std::vector<std::uint8_t> filled(n, 0);
  // Breadth-first from the painted border: each vertex starts at the mean of the known
  // neighbours it is reached from, so the sweeps below start close to the answer.
  std::vector<std::int32_t> frontier, next, order;
  for (std::size_t i = 0; i < n; ++i)
    if (known[i])
      for (std::size_t e = start[i]; e < start[i + 1]; ++e)
        if (!known[static_cast<std::size_t>(neighbour[e])]) {
          frontier.push_back(static_cast<std::int32_t>(i));
          break;
        }
  while (!frontier.empty()) {
    next.clear();
    for (const std::int32_t v : frontier)
      for (std::size_t e = start[v]; e < start[v + 1]; ++e) {
        const std::int32_t u = neighbour[e];
        if (known[u] || filled[u]) continue;
        filled[u] = 1;
        next.push_back(u);
      }
    for (const std::int32_t u : next) {
      float sum[4] = {0, 0, 0, 0};
      int count = 0;
      for (std::size_t e = start[u]; e < start[u + 1]; ++e) {
        const std::int32_t w = neighbour[e];
        if (!known[w]) continue;
        for (int c = 0; c < channels; ++c) sum[c] += colors.data[static_cast<std::size_t>(w) * channels + c];
        ++count;
      }
      for (int c = 0; c < channels; ++c) colors.data[static_cast<std::size_t>(u) * channels + c] = sum[c] / count;
    }
    for (const std::int32_t u : next) known[u] = 1;
    order.insert(order.end(), next.begin(), next.end());
    frontier.swap(next);
  }
  // Jacobi sweeps towards the harmonic interpolation (each filled vertex the mean of its
  // neighbours, painted ones fixed), until no colour moves by 1/1000 of an 8-bit step.
  std::vector<float> updated(order.size() * channels);
  constexpr int kMaxSweeps = 500;
  for (int sweep = 0; sweep < kMaxSweeps && !order.empty(); ++sweep) {
    float change = 0.f;
    for (std::size_t j = 0; j < order.size(); ++j) {
      const std::int32_t u = order[j];
      float sum[4] = {0, 0, 0, 0};
      for (std::size_t e = start[u]; e < start[u + 1]; ++e)
        for (int c = 0; c < channels; ++c) sum[c] += colors.data[static_cast<std::size_t>(neighbour[e]) * channels + c];
      const auto degree = static_cast<float>(start[u + 1] - start[u]);
      for (int c = 0; c < channels; ++c) updated[j * channels + c] = sum[c] / degree;
    }
    for (std::size_t j = 0; j < order.size(); ++j)
      for (int c = 0; c < channels; ++c) {
        float& v = colors.data[static_cast<std::size_t>(order[j]) * channels + c];
        change = std::max(change, std::fabs(updated[j * channels + c] - v));
        v = updated[j * channels + c];
      }
    if (change < 0.001f / 255.f) break;
  }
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
