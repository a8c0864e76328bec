// Render-layer benchmarks (issue 3): rasterize + render_color of CGAL's bunny00 (75k faces) at
// the painting resolution 1200x1200, and the render part of one painting view (rasterise,
// colour render of the atlas, meta-texture render). Numbers go to docs/RENDERING.md.
//   build-NAME/bench/render_bench --benchmark_min_time=2
#include <benchmark/benchmark.h>

#include "bench_main.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>

#include "core/method_config.h"
#include "geometry/mesh.h"
#include "io/mesh_io.h"
#include "render/camera.h"
#include "render/rasterizer.h"
#include "render/texture_sampling.h"

namespace {

namespace fs = std::filesystem;
using namespace texture;

// bunny00 from Debian's libcgal-demo data (bench_main.h), normalised as the painting loop does. It has no UVs: a spherical projection gives it some
// (the render cost does not depend on what the UVs are).
const Mesh& bunny() {
  static const Mesh mesh = [] {
    const fs::path off = bench::cgal_mesh_path("bunny00");
    if (!fs::exists(off)) {
      std::fprintf(stderr, "render_bench: needs libcgal-demo (/usr/share/doc/libcgal-dev/data.tar.gz)\n");
      std::exit(1);
    }
    const MethodConfig config;
    Mesh m = load_mesh(off.string());
    normalize_mesh(m, config.geometry.normalize_scale, config.geometry.normalize_y_shift);
    const Eigen::Vector3f centre(0.f, 0.25f, 0.f);
    for (const auto& p : m.positions) {
      const Eigen::Vector3f d = (p - centre).normalized();
      m.uvs.emplace_back(0.5f + std::atan2(d.x(), d.z()) / 6.2831853f, 0.5f + std::asin(std::clamp(d.y(), -1.f, 1.f)) / 3.14159265f);
    }
    m.uv_faces = m.faces;
    return m;
  }();
  return mesh;
}

Image random_texture(int size, int channels) {
  Image t(size, size, channels);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  for (auto& v : t.data) v = u(rng);
  return t;
}

Camera default_view(int size) { return orbit_camera(MethodConfig().camera.views[0], MethodConfig().camera, size); }

void BM_Rasterize(benchmark::State& state) {
  const Mesh& mesh = bunny();
  const Camera cam = default_view(static_cast<int>(state.range(0)));
  RasterOptions options;
  options.threads = static_cast<int>(state.range(1));
  std::size_t pixels = 0;
  for (auto _ : state) {
    const RasterFrame f = rasterize(mesh, cam, options);
    pixels = object_pixel_count(f);
    benchmark::DoNotOptimize(f.face_id.data());
  }
  state.counters["faces"] = static_cast<double>(mesh.faces.size());
  state.counters["object_px"] = static_cast<double>(pixels);
}
BENCHMARK(BM_Rasterize)->Args({1200, 0})->Args({1200, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

// The same into one frame reused across calls (what a painting loop does).
void BM_RasterizeReuse(benchmark::State& state) {
  const Mesh& mesh = bunny();
  const Camera cam = default_view(static_cast<int>(state.range(0)));
  RasterOptions options;
  options.threads = static_cast<int>(state.range(1));
  RasterFrame f;
  for (auto _ : state) {
    rasterize_into(mesh, cam, f, options);
    benchmark::DoNotOptimize(f.face_id.data());
  }
}
BENCHMARK(BM_RasterizeReuse)->Args({1200, 0})->Args({1200, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RasterizeAndColor(benchmark::State& state) {
  const Mesh& mesh = bunny();
  const Camera cam = default_view(1200);
  const Image atlas = random_texture(1024, 3);
  const float background[3] = {1.f, 1.f, 1.f};
  for (auto _ : state) {
    const RasterFrame f = rasterize(mesh, cam);
    const Image colour = render_color(f, atlas, background);
    benchmark::DoNotOptimize(colour.data.data());
  }
}
BENCHMARK(BM_RasterizeAndColor)->Unit(benchmark::kMillisecond)->UseRealTime();

// The render part of one painting view: the frame, the atlas colour and the meta texture
// (z-normal cache + edit mask), all at 1200x1200 from a 1024x1024 atlas.
void BM_PerViewRender(benchmark::State& state) {
  const Mesh& mesh = bunny();
  const MethodConfig config;
  const Image atlas = random_texture(1024, 3);
  const Image meta = random_texture(1024, 2);
  const float background[3] = {1.f, 1.f, 1.f};
  std::size_t view = 0;
  RasterFrame f;
  for (auto _ : state) {
    const Camera cam = orbit_camera(config.camera.views[view++ % config.camera.views.size()], config.camera, 1200);
    rasterize_into(mesh, cam, f);
    const Image colour = render_color(f, atlas, background);
    const Image cache = render_texture_values(f, meta);
    benchmark::DoNotOptimize(colour.data.data());
    benchmark::DoNotOptimize(cache.data.data());
  }
}
BENCHMARK(BM_PerViewRender)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RenderColorOnly(benchmark::State& state) {
  const RasterFrame f = rasterize(bunny(), default_view(1200));
  const Image atlas = random_texture(1024, 3);
  const float background[3] = {1.f, 1.f, 1.f};
  for (auto _ : state) {
    const Image colour = render_color(f, atlas, background);
    benchmark::DoNotOptimize(colour.data.data());
  }
}
BENCHMARK(BM_RenderColorOnly)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

TEXTURE_BENCHMARK_MAIN()
