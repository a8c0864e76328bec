// The surface fill in a painting run (issue 28) on the bundled vase: every view paints a colour
// field that is a smooth function of position (gradient_view_generator.h), so the finished
// atlas can be compared with that field everywhere. RUN/filled.png must mark the inside (the
// surface no outside camera sees, coverage.json's enclosed part) and the filled texels must
// continue the painted colours around them -- far closer to the field than the mean colour.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "gradient_view_generator.h"
#include "image/image_io.h"
#include "pipeline/paint_run.h"
#include "render/view_planner.h"
#include "support/test_support.h"

namespace texture {
namespace {

namespace fs = std::filesystem;

// Position of every texel centre the UV triangles cover (NaN elsewhere).
std::vector<Eigen::Vector3f> texel_positions(const Mesh& mesh, int n) {
  std::vector<Eigen::Vector3f> out(static_cast<std::size_t>(n) * n, Eigen::Vector3f::Constant(NAN));
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    Eigen::Vector2f p[3];
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector2f& uv = mesh.uvs[mesh.uv_faces[f][k]];
      p[k] = {uv.x() * n, (1.f - uv.y()) * n};
    }
    const float area = (p[1] - p[0]).x() * (p[2] - p[0]).y() - (p[1] - p[0]).y() * (p[2] - p[0]).x();
    if (std::fabs(area) < 1e-12f) continue;
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({p[0].x(), p[1].x(), p[2].x()}))));
    const int x1 = std::min(n - 1, static_cast<int>(std::ceil(std::max({p[0].x(), p[1].x(), p[2].x()}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({p[0].y(), p[1].y(), p[2].y()}))));
    const int y1 = std::min(n - 1, static_cast<int>(std::ceil(std::max({p[0].y(), p[1].y(), p[2].y()}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const Eigen::Vector2f c(x + 0.5f, y + 0.5f);
        auto edge = [&](int a, int b) {
          return ((p[b] - p[a]).x() * (c - p[a]).y() - (p[b] - p[a]).y() * (c - p[a]).x()) / area;
        };
        const float w0 = edge(1, 2), w1 = edge(2, 0), w2 = edge(0, 1);
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const auto& t = mesh.faces[f];
        out[static_cast<std::size_t>(y) * n + x] =
            w0 * mesh.positions[t[0]] + w1 * mesh.positions[t[1]] + w2 * mesh.positions[t[2]];
      }
  }
  return out;
}

TEST(SurfaceFillRun, VaseInsideIsFilledFromTheSurfaceAroundIt) {
  MethodConfig c;
  c.camera.render_size = 256;
  c.crop.image_size = 128;
  c.atlas.texture_size = 256;
  c.guide.num_inference_steps = 1;
  c.guide.prompt = "a vase";
  c.coverage.samples = 20000;
  const PreparedMesh vase =
      prepare_mesh((test::source_dir() / "examples" / "vase.obj").string(), MeshLoadOptions{}, c);
  Eigen::Vector3f lo = vase.mesh.positions[0], hi = lo;
  for (const auto& p : vase.mesh.positions) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  // Horizontal gradients: the inside continues the outside across the rim.
  auto field = [&](const Eigen::Vector3f& p) -> std::array<float, 3> {
    const Eigen::Vector3f q = (p - lo).cwiseQuotient(hi - lo);
    return {0.2f + 0.6f * q.x(), 0.2f + 0.6f * q.z(), 0.5f};
  };
  test::GradientViewGenerator gen(vase.mesh, c, field);
  PaintJob job;
  job.run_dir = test::temp_dir("surface-fill-vase") / "run";
  job.quiet = true;
  job.turntable_frames = 0;
  job.save_view_images = false;
  ASSERT_TRUE(run_paint_job(vase, c, job, gen).complete);

  const Image filled = load_image((job.run_dir / "filled.png").string());
  const Image texture = load_image_rgb((job.run_dir / "texture.png").string());
  const int n = c.atlas.texture_size;
  ASSERT_EQ(filled.width, n);
  ASSERT_EQ(texture.width, n);

  // coverage.json reports the enclosed part, and filled.png marks it.
  const auto coverage = nlohmann::json::parse(read_file_text(job.run_dir / "coverage.json"));
  const double enclosed = coverage.at("enclosed_fraction").get<double>();
  EXPECT_GT(enclosed, 0.1);  // the bulb of the vase, under its neck
  // The samples none of the run's views saw (the enclosed part among them): their texels filled.
  ViewPlanner planner(vase.mesh, c);
  for (const ViewSpec& v : c.camera.views) planner.record(v);
  const SurfaceSamples& samples = planner.samples();
  double enclosed_area = 0, unseen_area = 0, unseen_filled = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (planner.outside().visible[i] == 0.f) enclosed_area += samples.weight[i];
    if (planner.coverage().states()[i] != SurfaceCoverage::unseen) continue;
    const int x = std::clamp(static_cast<int>(samples.uv[i].x() * n), 0, n - 1);
    const int y = std::clamp(static_cast<int>((1.f - samples.uv[i].y()) * n), 0, n - 1);
    unseen_area += samples.weight[i];
    unseen_filled += filled.at(x, y, 0) > 0.5f ? samples.weight[i] : 0.0;
  }
  EXPECT_NEAR(enclosed_area, enclosed, 1e-6);
  ASSERT_GT(unseen_area, enclosed);
  EXPECT_GT(unseen_filled / unseen_area, 0.95) << "filled.png does not mark the surface no view saw";

  // At the border of the filled region the fill continues its painted neighbours: measured
  // against the field on the filled texels next to a painted one, and against the mean colour.
  // (Deeper in, the field of the bulb is no harmonic continuation of the neck's colours, so
  // only the spread is asked there: not one flat colour.)
  const std::vector<Eigen::Vector3f> where = texel_positions(vase.mesh, n);
  auto on_surface = [&](int x, int y) { return !std::isnan(where[static_cast<std::size_t>(y) * n + x].x()); };
  auto is_filled = [&](int x, int y) { return filled.at(x, y, 0) > 0.5f; };
  double mean[3] = {0, 0, 0}, sum[3] = {0, 0, 0}, sum2[3] = {0, 0, 0};
  std::size_t painted = 0, count = 0, border = 0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      if (!on_surface(x, y) || is_filled(x, y)) continue;
      for (int ch = 0; ch < 3; ++ch) mean[ch] += texture.at(x, y, ch);
      ++painted;
    }
  ASSERT_GT(painted, 0u);
  for (double& m : mean) m /= static_cast<double>(painted);
  double fill_error = 0, mean_error = 0;
  for (int y = 1; y + 1 < n; ++y)
    for (int x = 1; x + 1 < n; ++x) {
      if (!on_surface(x, y) || !is_filled(x, y)) continue;
      for (int ch = 0; ch < 2; ++ch) {
        const double v = texture.at(x, y, ch);
        sum[ch] += v, sum2[ch] += v * v;
      }
      ++count;
      bool next_to_painted = false;
      for (auto [dx, dy] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}})
        next_to_painted = next_to_painted || (on_surface(x + dx, y + dy) && !is_filled(x + dx, y + dy));
      if (!next_to_painted) continue;
      const auto f = field(where[static_cast<std::size_t>(y) * n + x]);
      for (int ch = 0; ch < 2; ++ch) {
        fill_error += std::fabs(texture.at(x, y, ch) - f[ch]) / 2.0;
        mean_error += std::fabs(mean[ch] - f[ch]) / 2.0;
      }
      ++border;
    }
  ASSERT_GT(border, 0u);
  fill_error /= border;
  mean_error /= border;
  double spread = 0;  // standard deviation of the filled colours, red and green
  for (int ch = 0; ch < 2; ++ch) {
    const double m = sum[ch] / count;
    spread += std::sqrt(std::max(0.0, sum2[ch] / count - m * m)) / 2.0;
  }
  std::printf("vase: enclosed %.1f%%, unseen by the views %.1f%%, %zu filled texels (%zu at the border); mean "
              "|error| against the field at the border: fill %.4f, mean colour %.4f; spread of the filled colours "
              "%.3f\n",
              100 * enclosed, 100 * unseen_area, count, border, fill_error, mean_error, spread);
  EXPECT_LT(fill_error, 0.5 * mean_error);
  EXPECT_GT(spread, 0.03);  // not one flat colour
}

}  // namespace
}  // namespace texture
