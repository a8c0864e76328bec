# libFuzzer targets (TEXTURE_BUILD_FUZZ=ON, clang). scripts/fuzz.sh configures build-fuzz with
# ASan + fuzzer instrumentation for the whole tree and builds only these targets, so only the
# layers they link (core, image, geometry, io) are compiled.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "TEXTURE_BUILD_FUZZ needs clang (libFuzzer): configure with CXX=clang++ CC=clang")
endif()

# Every fuzz/*_fuzz.cpp is one target that links the io layer (the entry points under test).
file(GLOB fuzz_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cpp")
foreach(source ${fuzz_sources})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE texture_io)
  target_include_directories(${name} PRIVATE "${CMAKE_SOURCE_DIR}")
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address)
endforeach()

# Writes the seed corpus (one small valid file per format) for scripts/fuzz.sh.
add_executable(make_fuzz_seeds make_fuzz_seeds.cpp)
target_link_libraries(make_fuzz_seeds PRIVATE texture_io)
target_include_directories(make_fuzz_seeds PRIVATE "${CMAKE_SOURCE_DIR}")
target_link_options(make_fuzz_seeds PRIVATE -fsanitize=address)
