// The method's invariants on a real (tiny, random-weight) diffusion stack. Each test can fail:
// they compare atlases and masks the code computes, never constants of our own.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "core/error.h"
#include "image/ops.h"
#include "nn/diffusion_generator.h"
#include "pipeline/paint_run.h"
#include "pipeline/painter.h"
#include "pipeline/pipeline_fixtures.h"
#include "pipeline/run_dir.h"
#include "render/camera.h"
#include "render/rasterizer.h"

namespace texture {
namespace {

struct Scene {
  Mesh mesh;
  MethodConfig config;
  std::unique_ptr<DiffusionViewGenerator> generator;
};

Scene make_scene(int views = 4, const std::string& mode = "full") {
  Scene s;
  s.mesh = test::uv_sphere();
  normalize_mesh(s.mesh, 0.6f, 0.25f);
  s.config = test::fast_config(views);
  s.config.guide.mode = mode;
  const auto& models = test::tiny_models_dir();
  s.generator = std::make_unique<DiffusionViewGenerator>(
      s.config, DiffusionModelPaths{(models / "depth").string(), (models / "inpaint").string()});
  return s;
}

// Texels a bilinear lookup at (u, v) reads (grid_sample, align_corners=false, border, v flip):
// all four taps, or only the nearest one (the texel that dominates the pixel).
void mark_taps(float u, float v, int n, std::vector<std::uint8_t>& marks, bool nearest_only = false) {
  const float x = u * n - 0.5f, y = (1.f - v) * n - 0.5f;
  if (nearest_only) {
    const int xx = std::clamp(static_cast<int>(std::lround(x)), 0, n - 1);
    const int yy = std::clamp(static_cast<int>(std::lround(y)), 0, n - 1);
    marks[static_cast<size_t>(yy) * n + xx] = 1;
    return;
  }
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  for (int dy = 0; dy <= 1; ++dy)
    for (int dx = 0; dx <= 1; ++dx) {
      const int xx = std::clamp(x0 + dx, 0, n - 1), yy = std::clamp(y0 + dy, 0, n - 1);
      marks[static_cast<size_t>(yy) * n + xx] = 1;
    }
}

std::vector<std::uint8_t> texels_seen(const Mesh& mesh, const MethodConfig& c, const ViewSpec& view,
                                      const Image* weights = nullptr, bool nearest_only = false) {
  const int n = c.atlas.texture_size;
  std::vector<std::uint8_t> marks(static_cast<size_t>(n) * n, 0);
  const RasterFrame frame = rasterize(mesh, orbit_camera(view, c.camera, c.camera.render_size));
  // The projection never fits the silhouette band that erode(object, mask_erosion) removes
  // (the reference's choice), so "visible" means inside the eroded object.
  Mask object(frame.width, frame.height);
  object.data = frame.mask;
  const Mask inner = erode(object, c.projection.mask_erosion);
  for (size_t i = 0; i < frame.pixels(); ++i) {
    const bool use = weights ? frame.mask[i] && weights->data[i] > 0.f : inner.data[i] != 0;
    if (use) mark_taps(frame.uv[2 * i], frame.uv[2 * i + 1], n, marks, nearest_only);
  }
  return marks;
}

float max_abs_diff(const Image& a, const Image& b) {
  float m = 0.f;
  for (size_t i = 0; i < a.data.size(); ++i) m = std::max(m, std::fabs(a.data[i] - b.data[i]));
  return m;
}

TEST(Painter, FirstViewGeneratesTheWholeVisibleObject) {
  Scene s = make_scene(1);
  Painter painter(s.mesh, s.config, parse_paint_mode("full"), *s.generator);
  PaintState state = painter.initial_state();
  const ViewResult r = painter.paint_view(state);
  size_t object_pixels = 0, generated = 0, refined = 0;
  const RasterFrame frame = rasterize(s.mesh, orbit_camera(s.config.camera.views[0], s.config.camera, 128));
  for (size_t i = 0; i < frame.pixels(); ++i) {
    if (!frame.mask[i]) continue;
    ++object_pixels;
    generated += r.trimap.generate.data[i] && r.trimap.update.data[i];
    refined += r.trimap.refine.data[i];
  }
  EXPECT_GT(object_pixels, 1000u);
  EXPECT_EQ(generated, object_pixels);
  EXPECT_EQ(refined, 0u);
  EXPECT_TRUE(r.diffusion_input.width > 0);
}

TEST(Painter, KeepTexelsAreUnchangedAndAllVisibleTexelsGetPainted) {
  Scene s = make_scene(4);
  Painter painter(s.mesh, s.config, parse_paint_mode("full"), *s.generator);
  PaintState state = painter.initial_state();
  for (int v = 0; v < painter.view_count(); ++v) {
    const ViewResult r = painter.paint_view(state);
    // Texels that no pixel with a positive projection weight reads are keep for this view.
    const auto touched = texels_seen(s.mesh, s.config, s.config.camera.views[v], &r.projection_weights);
    size_t kept = 0;
    for (size_t t = 0; t < touched.size(); ++t) {
      if (touched[t]) continue;
      ++kept;
      for (int c = 0; c < 3; ++c)
        ASSERT_NEAR(state.texture.data[t * 3 + c], r.texture_before.data[t * 3 + c], 1.f / 255.f)
            << "view " << v << " changed keep texel " << t;
    }
    EXPECT_GT(kept, 0u);
  }
  // Every texel some view sees is painted (no sentinel colour left) before any filling.
  const auto painted = painted_texels(state.texture, s.config.trimap);
  size_t visible = 0;
  for (const auto& view : s.config.camera.views) {
    const auto seen = texels_seen(s.mesh, s.config, view, nullptr, /*nearest_only=*/true);
    for (size_t t = 0; t < seen.size(); ++t)
      if (seen[t]) {
        ++visible;
        EXPECT_TRUE(painted[t]) << "visible texel " << t << " still holds the sentinel colour";
      }
  }
  EXPECT_GT(visible, 0u);
}

TEST(Painter, SameSeedGivesTheSameAtlas) {
  Scene a = make_scene(2), b = make_scene(2);
  Painter pa(a.mesh, a.config, parse_paint_mode("full"), *a.generator);
  Painter pb(b.mesh, b.config, parse_paint_mode("full"), *b.generator);
  PaintState sa = pa.initial_state(), sb = pb.initial_state();
  for (int v = 0; v < 2; ++v) {
    pa.paint_view(sa);
    pb.paint_view(sb);
  }
  EXPECT_EQ(max_abs_diff(sa.texture, sb.texture), 0.f);
  // And another seed gives another atlas (so the check above is not vacuous).
  Scene c = make_scene(2);
  c.config.guide.seed = 7;
  c.generator = std::make_unique<DiffusionViewGenerator>(
      c.config, DiffusionModelPaths{(test::tiny_models_dir() / "depth").string(), (test::tiny_models_dir() / "inpaint").string()});
  Painter pc(c.mesh, c.config, parse_paint_mode("full"), *c.generator);
  PaintState sc = pc.initial_state();
  pc.paint_view(sc);
  pc.paint_view(sc);
  EXPECT_GT(max_abs_diff(sa.texture, sc.texture), 1e-3f);
}

TEST(Painter, NaiveModeRepaintsEverythingEachView) {
  Scene s = make_scene(2, "naive");
  Painter painter(s.mesh, s.config, parse_paint_mode("naive"), *s.generator);
  PaintState state = painter.initial_state();
  painter.paint_view(state);
  const ViewResult second = painter.paint_view(state);
  const RasterFrame frame = rasterize(s.mesh, orbit_camera(s.config.camera.views[1], s.config.camera, 128));
  for (size_t i = 0; i < frame.pixels(); ++i)
    if (frame.mask[i]) ASSERT_TRUE(second.trimap.update.data[i]) << "pixel " << i << " kept in naive mode";
  // The full method keeps part of the second view.
  Scene f = make_scene(2, "full");
  Painter full(f.mesh, f.config, parse_paint_mode("full"), *f.generator);
  PaintState fs = full.initial_state();
  full.paint_view(fs);
  const ViewResult second_full = full.paint_view(fs);
  size_t kept = 0;
  for (size_t i = 0; i < frame.pixels(); ++i) kept += frame.mask[i] && !second_full.trimap.update.data[i];
  EXPECT_GT(kept, 0u);
}

TEST(PaintRun, ResumeAfterAStopGivesTheSameAtlas) {
  Scene s = make_scene(5);
  PreparedMesh prepared;
  prepared.mesh = s.mesh;
  const auto dir = test::temp_dir("paint-resume");
  PaintJob job;
  job.quiet = true;
  job.turntable_frames = 2;
  job.turntable_size = 64;
  job.run_dir = dir / "whole";
  ASSERT_TRUE(run_paint_job(prepared, s.config, job, *s.generator).complete);

  job.run_dir = dir / "stopped";
  job.stop_after_views = 3;
  const PaintOutcome first = run_paint_job(prepared, s.config, job, *s.generator);
  EXPECT_FALSE(first.complete);
  EXPECT_EQ(first.views_painted, 3);
  job.stop_after_views = -1;
  job.resume = true;
  const PaintOutcome second = run_paint_job(prepared, s.config, job, *s.generator);
  EXPECT_TRUE(second.complete);
  EXPECT_EQ(second.views_painted, 2);

  const auto whole = load_checkpoint(dir / "whole"), resumed = load_checkpoint(dir / "stopped");
  ASSERT_TRUE(whole && resumed);
  EXPECT_EQ(max_abs_diff(whole->state.texture, resumed->state.texture), 0.f);
  EXPECT_EQ(max_abs_diff(whole->state.meta, resumed->state.meta), 0.f);
  for (const char* f : {"texture.png", "mesh.obj", "mesh.mtl", "mesh.glb", "turntable.png", "config.json",
                        "views/01/trimap.png", "views/05/atlas.png"})
    EXPECT_TRUE(std::filesystem::exists(dir / "stopped" / f)) << f;
  // Starting over in a folder that holds a run is refused (no silent overwrite).
  job.resume = false;
  EXPECT_THROW(run_paint_job(prepared, s.config, job, *s.generator), Error);
}

// The stages of a run add up to its time, "diffusion" is the generator's, and the generator
// splits its own time into UNet loop / VAE / text encoder / tensors.
TEST(PaintRun, TimeSplitsIntoStagesAndGeneratorParts) {
  Scene s = make_scene(2);
  class SlowGenerator : public ViewGenerator {
   public:
    explicit SlowGenerator(ViewGenerator& inner) : inner_(inner) {}
    Image generate(const ViewDiffusionInput& input, const std::function<void(int, int)>& on_step) override {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      return inner_.generate(input, on_step);
    }

   private:
    ViewGenerator& inner_;
  } slow(*s.generator);
  PreparedMesh prepared;
  prepared.mesh = s.mesh;
  PaintJob job;
  job.quiet = true;
  job.turntable_frames = 0;
  job.run_dir = test::temp_dir("paint-timing") / "run";
  const PaintOutcome outcome = run_paint_job(prepared, s.config, job, slow);
  ASSERT_TRUE(outcome.complete);
  const double diffusion = outcome.seconds_by_stage.at("diffusion");
  const double projection = outcome.seconds_by_stage.at("projection");
  const double other = outcome.seconds_by_stage.at("other");
  EXPECT_GE(diffusion, 0.4);  // both views' waits
  EXPECT_GT(projection, 0.0);
  EXPECT_GT(other, 0.0);

  const auto parts = s.generator->seconds_by_part();
  for (const char* name : {"load", "text_encoder", "unet_loop", "vae", "sampling_other"})
    ASSERT_TRUE(parts.count(name)) << name;
  EXPECT_GT(parts.at("unet_loop"), 0.0);
  EXPECT_GT(parts.at("vae"), 0.0);
  // Measured inside the generator's calls, so they fit in "diffusion" less the waits.
  const double inside = parts.at("text_encoder") + parts.at("unet_loop") + parts.at("vae") + parts.at("sampling_other");
  EXPECT_LE(inside, diffusion - 0.4 + 1e-6);
}

}  // namespace
}  // namespace texture
