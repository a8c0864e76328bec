// Cost of one training image of texture transfer (transfer/dataset.h): view draw, augmentation
// (p = 0.5 each, on the basis computed once), textured render, crop, resize to 512, depth prep.
//   build/bench/dataset_bench [--benchmark_filter=Bunny|Cow]
// CPU is the whole process's (every worker thread).
#include <benchmark/benchmark.h>

#include "bench_main.h"

#include "atlas/unwrap.h"
#include "core/method_config.h"
#include "io/mesh_io.h"
#include "transfer/dataset.h"

namespace texture {
namespace {

ConceptDataset make_dataset(const std::string& name) {
  const MethodConfig config;
  TexturedMesh source;
  source.mesh = load_mesh(bench::cgal_mesh_path(name));
  unwrap(source.mesh);
  normalize_mesh(source.mesh, config.geometry.normalize_scale, config.geometry.normalize_y_shift);
  source.texture = Image(512, 512, 3);
  for (int y = 0; y < 512; ++y)
    for (int x = 0; x < 512; ++x) {
      source.texture.at(x, y, 0) = static_cast<float>(((x / 32) + (y / 32)) % 2);
      source.texture.at(x, y, 1) = static_cast<float>(x) / 511.f;
      source.texture.at(x, y, 2) = static_cast<float>(y) / 511.f;
    }
  DatasetOptions options;
  options.images_per_direction = 64;
  return ConceptDataset(std::move(source), config, options);
}

void sample_loop(benchmark::State& state, const ConceptDataset& dataset) {
  int index = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(dataset.sample(index));
    index = (index + 37) % dataset.size();  // visit every direction
  }
}

void BM_DatasetSampleBunny(benchmark::State& state) {
  static const ConceptDataset dataset = make_dataset("bunny00");
  sample_loop(state, dataset);
}
void BM_DatasetSampleCow(benchmark::State& state) {
  static const ConceptDataset dataset = make_dataset("cow");
  sample_loop(state, dataset);
}
BENCHMARK(BM_DatasetSampleBunny)->Unit(benchmark::kMillisecond)->Iterations(24)->MeasureProcessCPUTime();
BENCHMARK(BM_DatasetSampleCow)->Unit(benchmark::kMillisecond)->Iterations(24)->MeasureProcessCPUTime();

}  // namespace
}  // namespace texture

TEXTURE_BENCHMARK_MAIN()
