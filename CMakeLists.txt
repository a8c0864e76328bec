cmake_minimum_required(VERSION 3.20)
project(texture_cpp VERSION 0.1.0 LANGUAGES CXX C)

# texture.cpp: one library (a static library per layer, see docs/ARCHITECTURE.md) and the
# `texture` CLI. Layers, bottom to top:
#   core -> image -> geometry -> io -> atlas, render -> paint, diffusion -> pipeline -> transfer -> cli
# diffusion is the only layer whose public API includes libtorch headers; paint uses libtorch
# only inside the translation unit of the reference's Adam projection.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(TEXTURE_BUILD_TESTS "Build the test suite" ON)
option(TEXTURE_BUILD_BENCH "Build the benchmarks" ON)
option(TEXTURE_BUILD_FUZZ "Build libFuzzer targets (needs clang)" OFF)
set(TEXTURE_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH
    "The shared folder with reference fixtures and tools (tests only)")

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(assimp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Torch REQUIRED)
find_package(ZLIB REQUIRED)
find_package(yaml-cpp REQUIRED)  # YAML configs (--config FILE.yaml)
find_path(STB_INCLUDE_DIR stb_image.h PATH_SUFFIXES stb REQUIRED)
find_path(SPECTRA_INCLUDE_DIR Spectra/SymEigsShiftSolver.h REQUIRED)
add_library(texture_stb INTERFACE)  # header-only: stb_image / stb_image_write / stb_image_resize
target_include_directories(texture_stb INTERFACE ${STB_INCLUDE_DIR})
add_library(texture_spectra INTERFACE)  # header-only eigen solvers
target_include_directories(texture_spectra INTERFACE ${SPECTRA_INCLUDE_DIR})

# Torch's exported flags (ABI define etc.) apply to the targets linking torch only.
add_library(texture_warnings INTERFACE)
target_compile_options(texture_warnings INTERFACE -Wall -Wextra -Wno-unused-parameter)

# texture_module(NAME [TORCH] DEPS ...): a static library from src/NAME/*.cpp.
function(texture_module name)
  cmake_parse_arguments(M "TORCH" "" "DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_SOURCE_DIR}/src/${name}/*.cpp")
  if(NOT sources)  # a layer that is still headers only
    add_library(texture_${name} INTERFACE)
    target_include_directories(texture_${name} INTERFACE "${CMAKE_SOURCE_DIR}/src")
    target_link_libraries(texture_${name} INTERFACE ${M_DEPS})
    if(M_TORCH)
      target_link_libraries(texture_${name} INTERFACE ${TORCH_LIBRARIES})
    endif()
    return()
  endif()
  add_library(texture_${name} STATIC ${sources})
  target_include_directories(texture_${name} PUBLIC "${CMAKE_SOURCE_DIR}/src")
  target_link_libraries(texture_${name} PUBLIC ${M_DEPS} PRIVATE texture_warnings)
  if(M_TORCH)
    target_link_libraries(texture_${name} PUBLIC ${TORCH_LIBRARIES})
  endif()
  set_target_properties(texture_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

texture_module(core DEPS nlohmann_json::nlohmann_json yaml-cpp Threads::Threads)
target_compile_definitions(texture_core PUBLIC TEXTURE_VERSION="${PROJECT_VERSION}")
texture_module(image DEPS texture_core texture_stb)
texture_module(geometry DEPS texture_image Eigen3::Eigen texture_spectra)
texture_module(io DEPS texture_geometry texture_image texture_stb assimp::assimp ZLIB::ZLIB)
# Debian's assimp decodes Draco-compressed glTF with libdraco; the pre-check decodes it with the
# same library to compare with the accessors (without it, Draco files are refused).
find_package(draco QUIET)
if(draco_FOUND)
  target_link_libraries(texture_io PRIVATE draco::draco)
  target_compile_definitions(texture_io PRIVATE TEXTURE_HAVE_DRACO)
endif()
texture_module(atlas DEPS texture_geometry)
texture_module(render DEPS texture_geometry texture_image)
# paint: trimap, crop, projection. libtorch only for the reference's Adam projection path.
texture_module(paint TORCH DEPS texture_render texture_atlas texture_io)
# ICU: Unicode categories, case mapping and NFC for the CLIP tokenizer's text cleaning.
find_package(ICU REQUIRED COMPONENTS uc)
texture_module(diffusion TORCH DEPS texture_core texture_image texture_io ICU::uc)
# A CUDA build of libtorch (a download, PyTorch's wheel): GPU memory statistics (runtime.h).
if(TARGET c10_cuda OR TARGET torch_cuda)
  target_compile_definitions(texture_diffusion PRIVATE TEXTURE_WITH_CUDA=1)
endif()
# report: RUN/report.html (three.js viewer, views, facts), summary.json; torch-free. The page
# embeds three.js and Chart.js from Debian's libjs-three / libjs-chart.js (scripts/install-deps.sh);
# their folders are found here and can be overridden at run time ($TEXTURE_THREE_DIR, $TEXTURE_CHARTJS_DIR).
find_path(TEXTURE_THREE_DIR three.min.js PATHS /usr/share/javascript/three NO_DEFAULT_PATH)
find_path(TEXTURE_CHARTJS_DIR chart.min.js PATHS /usr/share/javascript/chart.js NO_DEFAULT_PATH)
if(NOT TEXTURE_THREE_DIR OR NOT TEXTURE_CHARTJS_DIR)
  message(WARNING "libjs-three / libjs-chart.js not found: report pages fail until they are installed (scripts/install-deps.sh)")
endif()
texture_module(report DEPS texture_io texture_render)
foreach(lib THREE CHARTJS)
  if(TEXTURE_${lib}_DIR)
    target_compile_definitions(texture_report PRIVATE TEXTURE_${lib}_DIR="${TEXTURE_${lib}_DIR}")
  endif()
endforeach()
# pipeline: the painting / editing loop that joins paint and diffusion.
texture_module(pipeline TORCH DEPS texture_paint texture_diffusion texture_report)
texture_module(transfer TORCH DEPS texture_pipeline)

# The CLI: each src/cli/*.cpp registers its own subcommands (see src/cli/registry.h), so the
# files are compiled straight into the executable (static registration survives linking).
file(GLOB cli_sources CONFIGURE_DEPENDS "${CMAKE_SOURCE_DIR}/src/cli/*.cpp")
add_executable(texture ${cli_sources})
target_link_libraries(texture PRIVATE texture_transfer CLI11::CLI11 texture_warnings)
target_include_directories(texture PRIVATE "${CMAKE_SOURCE_DIR}/src")
# `texture demo` finds the bundled example here (or beside an installed binary).
target_compile_definitions(texture PRIVATE TEXTURE_EXAMPLES_DIR="${CMAKE_SOURCE_DIR}/examples")
install(DIRECTORY examples/ DESTINATION share/texture/examples)
install(TARGETS texture RUNTIME DESTINATION bin)

if(TEXTURE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TEXTURE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(TEXTURE_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
