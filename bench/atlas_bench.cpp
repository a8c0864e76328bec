// UV unwrap speed and quality on Debian's libcgal-demo meshes (issue 4). One benchmark per
// mesh; counters report the atlas metrics (as tests/tools/atlas_check.py defines them) next to the time.
//   build-*/atlas_bench [--benchmark_filter=armadillo]
// The meshes come from bench_main.h's cgal_mesh_path ($TEXTURE_CGAL_MESHES, else the
// libcgal-demo tarball extracted once). With $TEXTURE_ATLAS_BENCH_OUT set, each unwrapped mesh
// is also written there as NAME.obj, for tests/tools/atlas_check.py (docs/ATLAS.md).
#include <benchmark/benchmark.h>

#include "bench_main.h"

#include <cstdlib>
#include <filesystem>
#include <string>

#include "atlas/unwrap.h"
#include "io/mesh_io.h"
#include "io/obj_export.h"

namespace {

namespace fs = std::filesystem;

void BM_Unwrap(benchmark::State& state, const std::string& name) {
  const fs::path path = texture::bench::cgal_mesh_path(name);
  if (!fs::exists(path)) {
    state.SkipWithError(("missing " + path.string()).c_str());
    return;
  }
  const texture::Mesh mesh = texture::load_mesh(path.string());
  texture::UnwrapStats stats;
  texture::Mesh m;
  for (auto _ : state) {
    m = mesh;
    stats = texture::unwrap(m);
    benchmark::DoNotOptimize(m.uvs.data());
  }
  if (const char* out = std::getenv("TEXTURE_ATLAS_BENCH_OUT")) {
    fs::create_directories(out);
    texture::save_obj((fs::path(out) / (name + ".obj")).string(), m, nullptr);
  }
  state.counters["faces"] = stats.faces;
  state.counters["charts"] = stats.charts;
  state.counters["utilization"] = stats.utilization;
  state.counters["stretch_l2"] = stats.stretch_l2;
  state.counters["stretch_p99"] = stats.stretch_max;
  state.counters["overlap"] = stats.overlap;
}

const char* kMeshes[] = {"elephant", "cow", "nefertiti", "knot1", "homer", "lion", "camel",
                         "ChineseDragon-10kv", "bear", "mannequin-devil", "man", "armadillo", "bunny00"};

const bool registered = [] {
  for (const char* name : kMeshes)
    benchmark::RegisterBenchmark(("unwrap/" + std::string(name)).c_str(), BM_Unwrap, std::string(name))
        ->Unit(benchmark::kMillisecond)
        ->Iterations(1)
        ->Repetitions(3)
        ->ReportAggregatesOnly(false);
  return true;
}();

}  // namespace

TEXTURE_BENCHMARK_MAIN()
