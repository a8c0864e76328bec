find_package(benchmark REQUIRED)
# bench/*_bench.cpp -> one Google Benchmark executable each.
file(GLOB bench_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp")
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE texture_nn_tools benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE TEXTURE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endforeach()
