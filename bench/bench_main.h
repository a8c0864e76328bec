// Shared by the benchmark binaries: the CGAL meshes, and main(). In main, as the CLI does,
// freed buffers stay in the heap (core/memory.h), so per-view images are not page-faulted in
// anew on every iteration.
#pragma once

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "core/memory.h"

namespace texture::bench {

// NAME.off from $TEXTURE_CGAL_MESHES if set, else from Debian's libcgal-demo data, extracted
// once into the temp folder. The path may not exist (no libcgal-demo): callers check.
inline std::string cgal_mesh_path(const std::string& name) {
  if (const char* env = std::getenv("TEXTURE_CGAL_MESHES")) return (std::filesystem::path(env) / (name + ".off")).string();
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "texture-bench-cgal";
  const std::filesystem::path mesh = dir / "data" / "meshes" / (name + ".off");
  if (!std::filesystem::exists(mesh)) {
    std::filesystem::create_directories(dir);
    const std::string cmd = "tar -xzf /usr/share/doc/libcgal-dev/data.tar.gz -C '" + dir.string() + "' data/meshes";
    if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "could not extract the CGAL meshes\n");
  }
  return mesh.string();
}

}  // namespace texture::bench

#define TEXTURE_BENCHMARK_MAIN()                                          \
  int main(int argc, char** argv) {                                       \
    texture::keep_freed_memory_for_reuse();                               \
    benchmark::Initialize(&argc, argv);                                   \
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;     \
    benchmark::RunSpecifiedBenchmarks();                                  \
    benchmark::Shutdown();                                                \
    return 0;                                                             \
  }
