// Per-view cost of the painting loop's geometric half on bunny00 (CGAL, ~75k faces): render at
// 1200x1200 + trimap + projection into a 1024x1024 atlas, with the direct solver (goal <= 1 s
// on the 2-core dev machine) and with the reference's 200-step Adam; plus the parts.
//   ./build/bench/projection_bench [--benchmark_filter=...]
// The mesh is unwrapped once (atlas/unwrap.h) before timing.
#include <benchmark/benchmark.h>

#include "bench_main.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include "atlas/unwrap.h"
#include "core/method_config.h"
#include "core/stopwatch.h"
#include "image/ops.h"
#include "io/mesh_io.h"
#include "paint/projection.h"
#include "paint/texel_taps.h"
#include "paint/trimap.h"
#include "nn/adam/projection_adam.h"
#include "render/camera.h"
#include "render/rasterizer.h"

namespace texture {
namespace {

namespace fs = std::filesystem;

struct Scene {
  MethodConfig cfg;
  Mesh mesh;
  Camera camera;
  Image truth, target, atlas, meta;
};

std::string bunny_path() {
  if (const char* p = std::getenv("TEXTURE_BENCH_MESH")) return p;
  return bench::cgal_mesh_path("bunny00");
}

Scene& scene() {
  static std::unique_ptr<Scene> s;
  if (s) return *s;
  s = std::make_unique<Scene>();
  s->mesh = load_mesh(bunny_path());
  UnwrapOptions u;
  u.resolution = s->cfg.atlas.texture_size;
  unwrap(s->mesh, u);
  normalize_mesh(s->mesh, s->cfg.geometry.normalize_scale, s->cfg.geometry.normalize_y_shift);
  const int size = s->cfg.camera.render_size, n = s->cfg.atlas.texture_size;
  s->camera = orbit_camera(s->cfg.camera.views[0], s->cfg.camera, size);
  s->truth = Image(n, n, 3);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      s->truth.at(x, y, 0) = 0.5f + 0.3f * std::sin(0.05f * x);
      s->truth.at(x, y, 1) = 0.5f + 0.3f * std::cos(0.04f * y);
      s->truth.at(x, y, 2) = 0.4f;
    }
  const RasterFrame frame = rasterize(s->mesh, s->camera);
  const Image bg(size, size, 3, 1.f);
  s->target = render_from_frame(frame, s->truth, &bg, true);
  const auto& dc = s->cfg.trimap.default_color;
  s->atlas = Image(n, n, 3);
  for (std::size_t i = 0; i < static_cast<std::size_t>(n) * n; ++i)
    for (int c = 0; c < 3; ++c) s->atlas.data[3 * i + c] = dc[c];
  s->meta = Image(n, n, 3, 0.f);
  return *s;
}

// One painting-loop view without the diffusion: what `texture project` and `texture paint`
// do per view around the sampler. The frame is reused across calls (rasterize_into), as the
// painting loop does. Counters (seconds per view, averaged over the iterations): render =
// rasterise + colour and meta renders, trimap = its inputs + calculate_trimap, mask = m_s
// (erode, dilate, blur), taps = the taps and normal equations of both systems, solve = both
// CG runs (for adam: the whole fit).
struct ViewTimes {
  double render = 0, trimap = 0, mask = 0, taps = 0, solve = 0;
};

void one_view(const Scene& s, const std::string& solver, benchmark::State& state, ViewTimes& sum) {
  static RasterFrame frame;
  Image atlas = s.atlas, meta = s.meta;
  auto t = SteadyClock::now();
  rasterize_into(s.mesh, s.camera, frame);
  const Image rgb_raw = render_from_frame(frame, atlas, &s.target, true);
  Image z_cache = render_from_frame(frame, meta, nullptr, false);
  const double render_s = seconds_since(t);
  t = SteadyClock::now();
  const TrimapInputs ti = trimap_inputs_from_render(frame, rgb_raw, z_cache);
  const Trimap trimap = calculate_trimap(ti, TrimapMode::generation, s.cfg.trimap);
  const double trimap_s = seconds_since(t);
  ProjectionConfig pc = s.cfg.projection;
  pc.solver = solver;
  ProjectBackInputs pb;
  pb.frame = &frame;
  pb.background = s.target;
  pb.target = s.target;
  pb.update_mask = trimap.update;
  pb.z_normals = ti.z_normals;
  t = SteadyClock::now();
  const ProjectionResult r = project_back(pb, z_cache, atlas, meta, pc);
  const double project_s = seconds_since(t);
  sum.render += render_s;
  sum.trimap += trimap_s;
  sum.mask += project_s - r.seconds;
  sum.taps += solver == "direct" ? r.system_seconds : 0.0;
  sum.solve += solver == "direct" ? r.cg_seconds : r.seconds;
  state.counters["loss"] = r.loss.total();
  state.counters["it_rgb"] = r.iterations_rgb;
  state.counters["it_meta"] = solver == "direct" ? r.iterations_meta : r.iterations;
  benchmark::DoNotOptimize(atlas.data.data());
}

void set_times(benchmark::State& state, const ViewTimes& sum) {
  const auto avg = benchmark::Counter::kAvgIterations;
  state.counters["render_s"] = benchmark::Counter(sum.render, avg);
  state.counters["trimap_s"] = benchmark::Counter(sum.trimap, avg);
  state.counters["mask_s"] = benchmark::Counter(sum.mask, avg);
  state.counters["taps_s"] = benchmark::Counter(sum.taps, avg);
  state.counters["solve_s"] = benchmark::Counter(sum.solve, avg);
}

void BM_ViewDirect(benchmark::State& state) {
  const Scene& s = scene();
  ViewTimes sum;
  for (auto _ : state) one_view(s, "direct", state, sum);
  set_times(state, sum);
}
// CPU = the whole process's CPU time (every worker thread), so on an idle 2-core machine the
// wall time lies between CPU / 2 and CPU.
BENCHMARK(BM_ViewDirect)->Unit(benchmark::kMillisecond)->Iterations(5)->MeasureProcessCPUTime();

void BM_ViewAdam(benchmark::State& state) {
  const Scene& s = scene();
  ViewTimes sum;
  install_adam_projection();  // project_back's "adam" solver (libtorch, nn/adam/)
  for (auto _ : state) one_view(s, "adam", state, sum);
  set_times(state, sum);
}
BENCHMARK(BM_ViewAdam)->Unit(benchmark::kMillisecond)->Iterations(1)->MeasureProcessCPUTime();

void BM_Rasterize(benchmark::State& state) {
  const Scene& s = scene();
  for (auto _ : state) benchmark::DoNotOptimize(rasterize(s.mesh, s.camera).mask.data());
}
BENCHMARK(BM_Rasterize)->Unit(benchmark::kMillisecond);

void BM_Trimap(benchmark::State& state) {
  const Scene& s = scene();
  const RasterFrame frame = rasterize(s.mesh, s.camera);
  const Image rgb_raw = render_from_frame(frame, s.atlas, &s.target, true);
  const Image z_cache = render_from_frame(frame, s.meta, nullptr, false);
  const TrimapInputs ti = trimap_inputs_from_render(frame, rgb_raw, z_cache);
  for (auto _ : state) benchmark::DoNotOptimize(calculate_trimap(ti, TrimapMode::generation, s.cfg.trimap).update.data.data());
}
BENCHMARK(BM_Trimap)->Unit(benchmark::kMillisecond);

void BM_Dilate1200(benchmark::State& state) {
  Mask m(1200, 1200);
  for (std::size_t i = 0; i < m.size(); i += 97) m.data[i] = 1;
  for (auto _ : state) benchmark::DoNotOptimize(dilate(m, static_cast<int>(state.range(0))).data.data());
}
BENCHMARK(BM_Dilate1200)->Arg(19)->Arg(31)->Unit(benchmark::kMillisecond);

void BM_Blur1200(benchmark::State& state) {
  Image img(1200, 1200, 1, 0.f);
  for (std::size_t i = 0; i < img.data.size(); i += 7) img.data[i] = 1.f;
  for (auto _ : state) benchmark::DoNotOptimize(gaussian_blur(img, 21, 16.f).data.data());
}
BENCHMARK(BM_Blur1200)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace texture

TEXTURE_BENCHMARK_MAIN()
