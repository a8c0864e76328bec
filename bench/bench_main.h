// The main() of every benchmark binary: as the CLI does, freed buffers stay in the heap
// (core/memory.h), so per-view images are not page-faulted in anew on every iteration.
#pragma once

#include <benchmark/benchmark.h>

#include "core/memory.h"

#define TEXTURE_BENCHMARK_MAIN()                                          \
  int main(int argc, char** argv) {                                       \
    texture::keep_freed_memory_for_reuse();                               \
    benchmark::Initialize(&argc, argv);                                   \
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;     \
    benchmark::RunSpecifiedBenchmarks();                                  \
    benchmark::Shutdown();                                                \
    return 0;                                                             \
  }
