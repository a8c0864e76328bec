// Painting onto the vertices (`--colors vertex`, issue 28) on the bundled vase: every view paints a
// colour field that is a smooth function of position (gradient_view_generator.h), so the vertex
// colours can be measured against it. A painted view's render of the fitted vertex colours must
// match the view's painted image where the projection used it (PSNR, beside the atlas's), the
// run writes mesh.ply and mesh.glb with the colours, and the vertices no view painted (the
// inside of the vase: filled.ply) continue the painted colours around them.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <tuple>

#include <nlohmann/json.hpp>

#include "gradient_view_generator.h"
#include "core/file_util.h"
#include "io/mesh_io.h"
#include "pipeline/paint_run.h"
#include "support/test_support.h"

namespace texture {
namespace {

namespace fs = std::filesystem;

MethodConfig small_config(const char* target) {
  MethodConfig c;
  c.camera.render_size = 256;
  c.crop.image_size = 128;
  c.atlas.texture_size = 256;
  c.guide.num_inference_steps = 1;
  c.guide.prompt = "a vase";
  c.coverage.samples = 20000;
  c.projection.target = target;
  return c;
}

struct Field {
  Eigen::Vector3f lo, hi;
  std::array<float, 3> operator()(const Eigen::Vector3f& p) const {
    const Eigen::Vector3f q = (p - lo).cwiseQuotient(hi - lo);
    return {0.2f + 0.6f * q.x(), 0.2f + 0.6f * q.z(), 0.3f + 0.4f * q.y()};
  }
};

Field field_of(const Mesh& mesh) {
  Field f{mesh.positions[0], mesh.positions[0]};
  for (const auto& p : mesh.positions) f.lo = f.lo.cwiseMin(p), f.hi = f.hi.cwiseMax(p);
  return f;
}

// PSNR of the projection's render against the painted field where the projection weighed the view.
double first_view_psnr(const char* target) {
  const MethodConfig c = small_config(target);
  const PreparedMesh vase = prepare_mesh((test::source_dir() / "examples" / "vase.obj").string(), MeshLoadOptions{}, c,
                                         paint_uv_policy(c, false));
  const Field field = field_of(vase.mesh);
  test::GradientViewGenerator gen(vase.mesh, c, field);
  Painter painter(vase.mesh, c, PaintMode{}, gen);
  PaintState state = painter.initial_state();
  const ViewResult r = painter.paint_view(state);
  const RasterFrame frame = rasterize(vase.mesh, orbit_camera(c.camera.views[0], c.camera, c.camera.render_size));
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < frame.pixels(); ++i) {
    if (!(r.projection_weights.data[i] > 0) || frame.face_id[i] < 0) continue;
    const Eigen::Vector3i& f = vase.mesh.faces[frame.face_id[i]];
    Eigen::Vector3f p = Eigen::Vector3f::Zero();
    for (int k = 0; k < 3; ++k) p += frame.barycentric[3 * i + k] * vase.mesh.positions[f[k]];
    const auto want = field(p);
    for (int ch = 0; ch < 3; ++ch) {
      const double d = r.projection.rgb_render.data[3 * i + ch] - want[ch];
      sum += d * d;
      ++n;
    }
  }
  EXPECT_GT(n, 3000u);
  return 10 * std::log10(1.0 / (sum / static_cast<double>(n)));
}

TEST(VertexColorRun, APaintedViewRendersBackAsItWasPainted) {
  const double vertex = first_view_psnr("vertex");
  const double atlas = first_view_psnr("atlas");
  std::printf(
      "first view of the vase, render of the fit against the painted field: vertex colours %.1f dB, "
      "atlas %.1f dB\n",
      vertex, atlas);
  // The vase has 3842 vertices for ~20k object pixels: the field is smooth, so both fit it closely
  // (the crop's resampling of the painted image is most of what is left).
  EXPECT_GT(vertex, 30.0);
  EXPECT_GT(atlas, 30.0);
}

using Key = std::tuple<float, float, float>;
Key key_of(const Eigen::Vector3f& p) { return {p.x(), p.y(), p.z()}; }

TEST(VertexColorRun, VaseWritesColouredPlyAndGlbAndFillsTheInside) {
  const MethodConfig c = small_config("vertex");
  const PreparedMesh vase = prepare_mesh((test::source_dir() / "examples" / "vase.obj").string(), MeshLoadOptions{}, c,
                                         paint_uv_policy(c, false));
  const Field field = field_of(vase.mesh);
  test::GradientViewGenerator gen(vase.mesh, c, field);
  PaintJob job;
  job.run_dir = test::temp_dir("vertex-colors-vase") / "run";
  job.quiet = true;
  job.turntable_frames = 2;
  job.save_view_images = false;
  ASSERT_TRUE(run_paint_job(vase, c, job, gen).complete);
  EXPECT_FALSE(fs::exists(job.run_dir / "texture.png"));
  EXPECT_FALSE(fs::exists(job.run_dir / "filled.png"));
  // summary.json reports each view's fit: the render of the fitted vertex colours against the view.
  const auto summary = nlohmann::json::parse(read_file_text(job.run_dir / "summary.json"));
  ASSERT_EQ(summary.at("views").size(), c.camera.views.size());
  for (const auto& v : summary.at("views")) EXPECT_GT(v.at("fit_psnr_db").get<double>(), 30.0) << v.dump();

  // Exports are in the frame the mesh was read in; the field is defined on the painted frame.
  const Mesh ply = load_mesh((job.run_dir / "mesh.ply").string());
  const Mesh glb = load_mesh((job.run_dir / "mesh.glb").string());
  const Mesh filled = load_mesh((job.run_dir / "filled.ply").string());
  ASSERT_TRUE(ply.has_colors());
  ASSERT_TRUE(glb.has_colors());
  ASSERT_TRUE(filled.has_colors());
  ASSERT_EQ(ply.positions.size(), vase.mesh.positions.size());
  std::map<Key, Eigen::Vector3f> glb_color, is_filled;
  for (std::size_t i = 0; i < glb.positions.size(); ++i) glb_color[key_of(glb.positions[i])] = glb.colors[i];
  for (std::size_t i = 0; i < filled.positions.size(); ++i) is_filled[key_of(filled.positions[i])] = filled.colors[i];

  double painted_error = 0, filled_error = 0, mean[3] = {0, 0, 0}, mean_error = 0;
  std::size_t painted = 0, fills = 0, glb_checked = 0;
  std::vector<std::size_t> filled_vertices;
  for (std::size_t i = 0; i < ply.positions.size(); ++i) {
    const Eigen::Vector3f p = vase.transform.apply(ply.positions[i]);
    const auto want = field(p);
    // COLOR_0 (linear float) and PLY (8-bit) agree to the PLY's rounding.
    if (const auto it = glb_color.find(key_of(ply.positions[i])); it != glb_color.end()) {
      EXPECT_LE((it->second - ply.colors[i]).cwiseAbs().maxCoeff(), 0.5f / 255 + 1e-4f) << i;
      ++glb_checked;
    }
    const auto f = is_filled.find(key_of(ply.positions[i]));
    ASSERT_NE(f, is_filled.end());
    double err = 0;
    for (int ch = 0; ch < 3; ++ch) err += std::fabs(ply.colors[i][ch] - want[ch]) / 3;
    if (f->second.x() > 0.5f) {
      filled_error += err;
      filled_vertices.push_back(i);
      ++fills;
    } else {
      painted_error += err;
      for (int ch = 0; ch < 3; ++ch) mean[ch] += ply.colors[i][ch];
      ++painted;
    }
  }
  EXPECT_EQ(glb_checked, ply.positions.size());
  ASSERT_GT(painted, 0u);
  ASSERT_GT(fills, 50u) << "the inside of the vase should be filled";
  // At the border of the filled region the fill continues its painted neighbours: measured on the
  // filled vertices with a painted neighbour, against the field and against the mean colour.
  // (Deeper in, the field of the bulb is no harmonic continuation of the neck's colours, so only
  // the spread is asked there: not one flat colour.)
  std::vector<std::uint8_t> vertex_filled(ply.positions.size(), 0), next_to_painted(ply.positions.size(), 0);
  for (const std::size_t i : filled_vertices) vertex_filled[i] = 1;
  for (const auto& f : ply.faces)
    for (int k = 0; k < 3; ++k)
      for (int l = 0; l < 3; ++l)
        if (vertex_filled[f[k]] && !vertex_filled[f[l]]) next_to_painted[f[k]] = 1;
  double border_error = 0, spread = 0, filled_mean = 0;
  std::size_t border = 0;
  for (const std::size_t i : filled_vertices) filled_mean += ply.colors[i][0] / fills;
  for (const std::size_t i : filled_vertices) {
    spread += std::pow(ply.colors[i][0] - filled_mean, 2) / fills;
    if (!next_to_painted[i]) continue;
    const auto want = field(vase.transform.apply(ply.positions[i]));
    for (int ch = 0; ch < 3; ++ch) {
      border_error += std::fabs(ply.colors[i][ch] - want[ch]) / 3;
      mean_error += std::fabs(mean[ch] / painted - want[ch]) / 3;
    }
    ++border;
  }
  ASSERT_GT(border, 20u);
  painted_error /= painted, filled_error /= fills, border_error /= border, mean_error /= border;
  std::printf(
      "vase vertex colours: painted %zu, mean |error| %.4f; filled %zu, mean |error| %.4f; at the border %zu, "
      "mean |error| %.4f (the mean colour there: %.4f); red spread of the filled %.4f\n",
      painted, painted_error, fills, filled_error, border, border_error, mean_error, std::sqrt(spread));
  EXPECT_LT(painted_error, 0.02);
  EXPECT_LT(border_error, 0.5 * mean_error);
  EXPECT_GT(std::sqrt(spread), 0.02) << "the filled vertices are one flat colour";
}

}  // namespace
}  // namespace texture
