// Vertex colours (`--colors vertex`, issue 28): the per-vertex render, the fill of unpainted
// vertices over the mesh's edges, and the projection's least-squares fit with the vertices as
// unknowns.
#include "paint/vertex_colors.h"

#include <gtest/gtest.h>

#include <cmath>

#include "geometry/mesh.h"
#include "paint/projection.h"
#include "render/camera.h"
#include "render/rasterizer.h"

namespace texture {
namespace {

// An n x n grid of vertices in the plane z = 0, [-0.5, 0.5]^2, two triangles a cell.
Mesh grid_mesh(int n) {
  Mesh m;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x)
      m.positions.emplace_back(static_cast<float>(x) / (n - 1) - 0.5f, static_cast<float>(y) / (n - 1) - 0.5f, 0.f);
  for (int y = 0; y + 1 < n; ++y)
    for (int x = 0; x + 1 < n; ++x) {
      const int a = y * n + x, b = a + 1, c = a + n, d = c + 1;
      m.faces.emplace_back(a, b, d);
      m.faces.emplace_back(a, d, c);
    }
  return m;
}

std::array<float, 3> linear_field(const Eigen::Vector3f& p) { return {0.5f + 0.6f * p.x(), 0.5f + 0.4f * p.y(), 0.3f}; }

TEST(VertexColors, FillContinuesALinearFieldAcrossAHole) {
  const int n = 41;
  const Mesh mesh = grid_mesh(n);
  Image colors = vertex_color_image(mesh.positions.size(), 3, {1.f, 0.f, 1.f});
  std::vector<std::uint8_t> painted(mesh.positions.size(), 1);
  double mean[3] = {0, 0, 0};
  std::size_t painted_count = 0, hole = 0;
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const Eigen::Vector3f& p = mesh.positions[i];
    if (p.head<2>().norm() < 0.3f) {  // the hole: a disc of about 13 vertices across
      painted[i] = 0;
      ++hole;
      continue;
    }
    const auto c = linear_field(p);
    for (int ch = 0; ch < 3; ++ch) colors.data[i * 3 + ch] = c[ch], mean[ch] += c[ch];
    ++painted_count;
  }
  ASSERT_GT(hole, 200u);
  const std::vector<std::uint8_t> filled = fill_vertices_from_surface(mesh, colors, painted);
  double fill_error = 0, mean_error = 0;
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    EXPECT_EQ(filled[i], painted[i] ? 0 : 1) << i;
    if (painted[i]) continue;
    const auto c = linear_field(mesh.positions[i]);
    for (int ch = 0; ch < 2; ++ch) {
      fill_error = std::max(fill_error, std::fabs(colors.data[i * 3 + ch] - double(c[ch])));
      mean_error = std::max(mean_error, std::fabs(mean[ch] / painted_count - c[ch]));
    }
  }
  // A linear field is harmonic on this grid: the fill reproduces it; the mean colour does not.
  std::printf("vertex fill: max error %.2e (mean colour %.2e) over %zu vertices\n", fill_error, mean_error, hole);
  EXPECT_LT(fill_error, 2e-3);
  EXPECT_GT(mean_error, 0.1);
}

TEST(VertexColors, RenderMixesTheCornersAndMarksUnpaintedParts) {
  const Mesh mesh = grid_mesh(5);
  MethodConfig config;
  const RasterFrame frame = rasterize(mesh, orbit_camera(ViewSpec{0.f, 90.f, 1.5f}, config.camera, 64));
  Image colors = vertex_color_image(mesh.positions.size(), 3, {0.f, 0.f, 0.f});
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const auto c = linear_field(mesh.positions[i]);
    for (int ch = 0; ch < 3; ++ch) colors.data[i * 3 + ch] = c[ch];
  }
  const Image render = render_vertex_colors(frame, mesh, colors, nullptr, true);
  std::size_t object = 0;
  for (std::size_t i = 0; i < frame.pixels(); ++i) {
    if (!frame.mask[i]) continue;
    ++object;
    const Eigen::Vector3i& f = mesh.faces[frame.face_id[i]];
    Eigen::Vector3f p = Eigen::Vector3f::Zero();
    for (int k = 0; k < 3; ++k) p += frame.barycentric[3 * i + k] * mesh.positions[f[k]];
    const auto c = linear_field(p);
    for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(render.data[i * 3 + ch], c[ch], 1e-4);
  }
  ASSERT_GT(object, 500u);
  // Unpainted vertices: a pixel mostly on them shows the sentinel colour, the rest only painted corners.
  std::vector<std::uint8_t> painted(mesh.positions.size(), 1);
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) painted[i] = mesh.positions[i].x() < 0.1f;
  const std::array<float, 3> sentinel{1.f, 0.f, 1.f};
  const Image marked = render_vertex_colors(frame, mesh, colors, nullptr, true, &painted, sentinel);
  std::size_t shown_sentinel = 0;
  for (std::size_t i = 0; i < frame.pixels(); ++i) {
    if (!frame.mask[i]) continue;
    const Eigen::Vector3i& f = mesh.faces[frame.face_id[i]];
    float on_painted = 0.f;
    for (int k = 0; k < 3; ++k) on_painted += painted[f[k]] ? frame.barycentric[3 * i + k] : 0.f;
    const bool is_sentinel =
        marked.data[i * 3] == 1.f && marked.data[i * 3 + 1] == 0.f && marked.data[i * 3 + 2] == 1.f;
    EXPECT_EQ(is_sentinel, on_painted < 0.5f) << i;
    shown_sentinel += is_sentinel;
  }
  EXPECT_GT(shown_sentinel, object / 4);
}

TEST(VertexColors, ProjectionFitsTheColoursThatRenderedTheView) {
  const Mesh mesh = grid_mesh(12);
  MethodConfig config;
  const RasterFrame frame = rasterize(mesh, orbit_camera(ViewSpec{20.f, 80.f, 1.4f}, config.camera, 128));
  Image truth = vertex_color_image(mesh.positions.size(), 3, {0.f, 0.f, 0.f});
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const Eigen::Vector3f& p = mesh.positions[i];
    const float c[3] = {0.5f + 0.4f * std::sin(9.f * p.x()), 0.5f + 0.4f * std::cos(7.f * p.y()), 0.2f + p.x() * p.x()};
    for (int ch = 0; ch < 3; ++ch) truth.data[i * 3 + ch] = c[ch];
  }
  ProjectionProblem p;
  p.frame = &frame;
  p.background = Image(128, 128, 3, 0.f);
  p.target = render_vertex_colors(frame, mesh, truth, &p.background, true);
  p.weights = Image(128, 128, 1, 0.f);
  p.z_cache = Image(128, 128, 1, 0.f);
  for (std::size_t i = 0; i < frame.pixels(); ++i)
    if (frame.mask[i]) p.weights.data[i] = 1.f, p.z_cache.data[i] = 0.7f;
  Image colors = vertex_color_image(mesh.positions.size(), 3, {1.f, 0.f, 1.f});
  Image meta = vertex_color_image(mesh.positions.size(), 3, {0.f, 0.f, 0.f});
  const ProjectionResult r = solve_projection_vertices(p, mesh, colors, meta);
  // Every vertex of the (fully visible) grid is determined by the pixels: the fit finds them.
  double max_error = 0, meta_error = 0;
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    for (int ch = 0; ch < 3; ++ch)
      max_error = std::max(max_error, std::fabs(double(colors.data[i * 3 + ch]) - truth.data[i * 3 + ch]));
    meta_error = std::max(meta_error, std::fabs(double(meta.data[i * 3]) - 0.7));
  }
  std::printf("vertex fit: max error %.2e, loss %.2e, %d + %d CG iterations\n", max_error, r.loss.rgb, r.iterations_rgb,
              r.iterations_meta);
  EXPECT_LT(max_error, 1e-3);
  EXPECT_LT(meta_error, 1e-3);
  EXPECT_LT(r.loss.rgb, 1e-8);
  // project_back with the atlas's adam solver is refused for vertex colours.
  ProjectBackInputs in;
  in.frame = &frame;
  in.background = p.background;
  in.target = p.target;
  in.update_mask = Mask(128, 128, 1);
  in.z_normals = Image(128, 128, 1, 0.5f);
  in.vertex_mesh = &mesh;
  Image z_cache = p.z_cache;
  ProjectionConfig adam;
  adam.solver = "adam";
  EXPECT_THROW(project_back(in, z_cache, colors, meta, adam), std::exception);
}

}  // namespace
}  // namespace texture
