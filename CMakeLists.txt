cmake_minimum_required(VERSION 3.20)
project(texture_cpp VERSION 0.1.0 LANGUAGES CXX C)

# texture.cpp: one library (a static library per layer, see docs/ARCHITECTURE.md) and the
# `texture` CLI. Layers, bottom to top:
#   core -> image -> geometry -> io -> atlas, render -> paint, models, report -> transfer, batch,
#   pipeline -> nn (all libtorch code) -> nn_tools -> cli (torch-free `texture`, and `texture-nn`);
#   api (include/texture/texture.h) over them.
# nn is the only layer that links libtorch, and only its sub-folder nn/diffusion/ has headers that
# include libtorch; every layer below it is torch-free (and so is the `texture` binary).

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
# Photos' EXIF orientation (Debian libexif-dev). find_path / find_library rather than
# pkg-config: the GPU machine's build (scripts/device/run.sh) finds it in an unpacked sysroot.
find_path(LIBEXIF_INCLUDE_DIR libexif/exif-data.h REQUIRED)
find_library(LIBEXIF_LIBRARY exif REQUIRED)
add_library(texture_stb INTERFACE)  # header-only: stb_image / stb_image_write / stb_image_resize
target_include_directories(texture_stb INTERFACE ${STB_INCLUDE_DIR})
add_library(texture_spectra INTERFACE)  # header-only eigen solvers
target_include_directories(texture_spectra INTERFACE ${SPECTRA_INCLUDE_DIR})
add_library(texture_exif INTERFACE)
target_include_directories(texture_exif INTERFACE ${LIBEXIF_INCLUDE_DIR})
target_link_libraries(texture_exif INTERFACE ${LIBEXIF_LIBRARY})

# Torch's exported flags (ABI define etc.) apply to the targets linking torch only.
add_library(texture_warnings INTERFACE)
target_compile_options(texture_warnings INTERFACE -Wall -Wextra -Wno-unused-parameter)

# texture_module(NAME [TORCH] [DIR FOLDER] [SOURCES f.cpp ...] [EXCLUDE f.cpp ...] DEPS ...):
# a static library from src/FOLDER/*.cpp (FOLDER defaults to NAME; SOURCES: only these files,
# EXCLUDE: all but these). DEPS are the layers (and libraries) it may use: the layering test
# (tests/layering.cmake) fails when a file includes a header of a layer outside them, and only
# TORCH modules may include libtorch (docs/ARCHITECTURE.md).
#
# The compiler enforces the same table: src/ is on no include path. Each module's headers are
# linked into an include root of its own, BUILD/layers/NAME/FOLDER/HEADER, the module exposes
# only that root, and a target sees the roots of what it links (PUBLIC, so transitively). An
# include of a layer the target does not link is "No such file" (tests/layering_probe/).
set_property(GLOBAL PROPERTY TEXTURE_MODULES "")

# texture_layer_root(NAME FOLDER HEADERS OUT): links HEADERS (absolute paths in src/FOLDER) into
# BUILD/layers/NAME/FOLDER/ and sets OUT to the root BUILD/layers/NAME. Stale links (a header
# removed or moved to another module) are removed first.
function(texture_layer_root name folder headers out)
  set(root "${CMAKE_BINARY_DIR}/layers/${name}")
  file(REMOVE_RECURSE "${root}")
  file(MAKE_DIRECTORY "${root}/${folder}")
  texture_link_headers("${root}" "${folder}" "${headers}")
  set(${out} "${root}" PARENT_SCOPE)
endfunction()
function(texture_link_headers root folder headers)
  file(MAKE_DIRECTORY "${root}/${folder}")
  foreach(header ${headers})
    get_filename_component(file_name "${header}" NAME)
    file(CREATE_LINK "${header}" "${root}/${folder}/${file_name}" SYMBOLIC)
  endforeach()
endfunction()

# The headers of src/FOLDER that belong to a module: all, those whose stem is one of ONLY's
# (when given), minus those whose stem is one of EXCEPT's.
function(texture_module_headers folder only except out)
  set(only_stems "")
  foreach(f ${only})
    get_filename_component(stem "${f}" NAME_WE)
    list(APPEND only_stems ${stem})
  endforeach()
  set(except_stems "")
  foreach(f ${except})
    get_filename_component(stem "${f}" NAME_WE)
    list(APPEND except_stems ${stem})
  endforeach()
  file(GLOB headers CONFIGURE_DEPENDS "${CMAKE_SOURCE_DIR}/src/${folder}/*.h")
  set(kept "")
  foreach(header ${headers})
    get_filename_component(stem "${header}" NAME_WE)
    if((NOT only OR stem IN_LIST only_stems) AND NOT stem IN_LIST except_stems)
      list(APPEND kept "${header}")
    endif()
  endforeach()
  set(${out} "${kept}" PARENT_SCOPE)
endfunction()
# A layer may span several folders (DIR nn nn/diffusion ...: nn holds all libtorch code in
# sub-folders, one concept each); SOURCES / EXCLUDE name files of the first folder.
function(texture_module name)
  cmake_parse_arguments(M "TORCH" "" "DIR;DEPS;SOURCES;EXCLUDE" ${ARGN})
  if(NOT M_DIR)
    set(M_DIR ${name})
  endif()
  list(GET M_DIR 0 first_dir)
  if(M_SOURCES)
    list(TRANSFORM M_SOURCES PREPEND "${CMAKE_SOURCE_DIR}/src/${first_dir}/" OUTPUT_VARIABLE sources)
  else()
    set(sources "")
    foreach(dir ${M_DIR})
      file(GLOB dir_sources CONFIGURE_DEPENDS "${CMAKE_SOURCE_DIR}/src/${dir}/*.cpp")
      list(APPEND sources ${dir_sources})
    endforeach()
    foreach(excluded ${M_EXCLUDE})
      list(REMOVE_ITEM sources "${CMAKE_SOURCE_DIR}/src/${first_dir}/${excluded}")
    endforeach()
  endif()
  # The layering test checks an include by its first folder ("nn/diffusion/unet.h": nn).
  set(top_dirs "")
  foreach(dir ${M_DIR})
    string(REGEX REPLACE "/.*" "" top "${dir}")
    list(APPEND top_dirs ${top})
  endforeach()
  list(REMOVE_DUPLICATES top_dirs)
  texture_record_layer(${name} "${top_dirs}" "${sources}" "${M_DEPS}" ${M_TORCH})
  texture_module_headers(${first_dir} "${M_SOURCES}" "${M_EXCLUDE}" headers)
  texture_layer_root(${name} ${first_dir} "${headers}" include_root)
  set(more_dirs ${M_DIR})
  list(REMOVE_AT more_dirs 0)
  foreach(dir ${more_dirs})
    texture_module_headers(${dir} "" "" dir_headers)
    texture_link_headers("${include_root}" "${dir}" "${dir_headers}")
  endforeach()
  if(NOT sources)  # a layer that is still headers only
    add_library(texture_${name} INTERFACE)
    target_include_directories(texture_${name} INTERFACE "${include_root}")
    target_link_libraries(texture_${name} INTERFACE ${M_DEPS})
    if(M_TORCH)
      target_link_libraries(texture_${name} INTERFACE ${TORCH_LIBRARIES})
    endif()
    return()
  endif()
  add_library(texture_${name} STATIC ${sources})
  target_include_directories(texture_${name} PUBLIC "${include_root}")
  target_link_libraries(texture_${name} PUBLIC ${M_DEPS} PRIVATE texture_warnings)
  if(M_TORCH)
    target_link_libraries(texture_${name} PUBLIC ${TORCH_LIBRARIES})
  endif()
  set_target_properties(texture_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# The layer table for the layering test: per layer its folder, sources, TORCH flag and the
# layers it may include (its DEPS that are layers, transitively, and itself).
function(texture_record_layer name dir sources deps torch)
  set(allowed ${dir})
  foreach(dep ${deps})
    if(dep MATCHES "^texture_(.*)$")
      get_property(known GLOBAL PROPERTY TEXTURE_MODULES)
      if(CMAKE_MATCH_1 IN_LIST known)
        get_property(dep_allowed GLOBAL PROPERTY TEXTURE_LAYER_${CMAKE_MATCH_1}_ALLOWED)
        list(APPEND allowed ${dep_allowed})
      endif()
    endif()
  endforeach()
  list(REMOVE_DUPLICATES allowed)
  set_property(GLOBAL APPEND PROPERTY TEXTURE_MODULES ${name})
  set_property(GLOBAL PROPERTY TEXTURE_LAYER_${name}_ALLOWED ${allowed})
  set_property(GLOBAL APPEND_STRING PROPERTY TEXTURE_LAYER_TABLE
               "set(LAYER_${name}_DIR \"${dir}\")\nset(LAYER_${name}_SOURCES \"${sources}\")\nset(LAYER_${name}_ALLOWED \"${allowed}\")\nset(LAYER_${name}_TORCH \"${torch}\")\n")
endfunction()

texture_module(core DEPS nlohmann_json::nlohmann_json yaml-cpp Threads::Threads)
target_compile_definitions(texture_core PUBLIC TEXTURE_VERSION="${PROJECT_VERSION}")
texture_module(image DEPS texture_core texture_stb texture_exif)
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
# paint: trimap, crop, projection; torch-free (the Adam solver is nn's, nn/adam/).
texture_module(paint DEPS texture_render texture_atlas texture_io)
# models: finding and identifying model folders, and the CLIP tokenizer; torch-free (only files
# are read), so `texture tokenize` and the run-state checks need no network binary.
# ICU: Unicode categories, case mapping and NFC for the tokenizer's text cleaning.
find_package(ICU REQUIRED COMPONENTS uc)
texture_module(models DEPS texture_core ICU::uc ZLIB::ZLIB)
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
# batch: `texture batch`'s manifest, claims, status, gallery and Slurm script; torch-free.
texture_module(batch DEPS texture_report)
# pipeline: the painting / editing loop over the ViewGenerator interface (pipeline/painter.h), run
# folders, run.json and the run rules (pipeline/run_plan.h: what --resume and edit take from a run); torch-free.
texture_module(pipeline DEPS texture_paint texture_report texture_models)
# transfer: the training data sets (`texture dataset`), torch-free; the trainer is nn's.
texture_module(transfer DEPS texture_paint)
# nn: all libtorch code, behind the interfaces of the layers below (pipeline/view_generator.h,
# paint/projection.h's solver hook) and pimpl headers:
#   nn/            the diffusion ViewGenerator, a run's and a batch's models
#   nn/diffusion/  the networks (CLIP, UNet, VAE, TAESD, DPT, U2-Net), schedulers, samplers, weights
#   nn/adam/       the reference's Adam projection (projection.solver adam)
#   nn/training/   the concept trainer (`texture learn`)
texture_module(nn TORCH DIR nn nn/diffusion nn/adam nn/training
               DEPS texture_pipeline texture_transfer texture_models texture_image texture_io)
# The 8-bit optimizer's per-element loop (1.7 G values a step at full size): without errno
# for sqrt the compiler vectorises the AdamW update; sqrt of a negative never occurs there.
set_source_files_properties(src/nn/training/blockwise8.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
# A CUDA build of libtorch (a download, PyTorch's wheel): GPU memory statistics (runtime.h).
if(TARGET c10_cuda OR TARGET torch_cuda)
  target_compile_definitions(texture_nn PRIVATE TEXTURE_WITH_CUDA=1)
endif()
# nn_tools: what `texture debug` and `texture bench` run (the reference fixtures' case files and
# runners, the benchmarks); linked by texture-nn, the tests and bench/, not by libtexture.so.
texture_module(nn_tools TORCH DIR nn/tools DEPS texture_nn)

# The CLI is two binaries (docs/ARCHITECTURE.md, "Two binaries"): `texture`, torch-free, runs
# the commands that need no network and execs `texture-nn` (beside it) with the same argv for
# the others; `texture-nn` has every command. Each src/cli/*.cpp registers its subcommands
# (src/cli/registry.h). A file that needs libtorch (nn) is
# listed here, one per line; every other src/cli/*.cpp is torch-free and in both binaries.
set(TEXTURE_NETWORK_CLI
    cmd_batch.cpp
    cmd_batch_run.cpp
    cmd_bench.cpp
    cmd_dataset_photos.cpp
    cmd_debug.cpp
    cmd_debug_diffusion.cpp
    cmd_debug_networks.cpp
    cmd_debug_paint.cpp
    cmd_debug_photo_networks.cpp
    cmd_demo.cpp
    cmd_depth.cpp
    cmd_edit.cpp
    cmd_learn.cpp
    cmd_make_tiny_model.cpp
    cmd_paint.cpp
    paint_options.cpp
    photo_inputs.cpp
    run_state.cpp
    nn_binary.cpp)
file(GLOB cli_light_sources CONFIGURE_DEPENDS "${CMAKE_SOURCE_DIR}/src/cli/*.cpp")
list(TRANSFORM TEXTURE_NETWORK_CLI PREPEND "${CMAKE_SOURCE_DIR}/src/cli/" OUTPUT_VARIABLE cli_network_sources)
list(REMOVE_ITEM cli_light_sources ${cli_network_sources} "${CMAKE_SOURCE_DIR}/src/cli/front_end.cpp")
set(texture_cli_light_deps texture_transfer texture_paint texture_report texture_models CLI11::CLI11)
texture_record_layer(cli cli "${cli_light_sources}" "${texture_cli_light_deps}" FALSE)
texture_record_layer(cli_nn cli "${cli_network_sources}" "texture_nn_tools;texture_nn;texture_batch" TRUE)
# The light commands are compiled once, as objects, into both binaries (static registration
# survives linking objects).
# The CLI's own headers: those of the network files (and the header-only ones only they use) are
# seen by texture-nn alone.
set(TEXTURE_NETWORK_CLI_HEADERS batch_command.h debug_registry.h)
texture_module_headers(cli "" "${TEXTURE_NETWORK_CLI};${TEXTURE_NETWORK_CLI_HEADERS}" cli_light_headers)
texture_module_headers(cli "" "" cli_all_headers)
set(cli_network_headers ${cli_all_headers})
list(REMOVE_ITEM cli_network_headers ${cli_light_headers})
texture_layer_root(cli cli "${cli_light_headers}" cli_light_root)
texture_layer_root(cli_nn cli "${cli_network_headers}" cli_network_root)
add_library(texture_cli_light OBJECT ${cli_light_sources})
target_include_directories(texture_cli_light PUBLIC "${cli_light_root}")
target_link_libraries(texture_cli_light PUBLIC ${texture_cli_light_deps} PRIVATE texture_warnings)
add_executable(texture-nn ${cli_network_sources})
target_include_directories(texture-nn PRIVATE "${cli_network_root}")
target_link_libraries(texture-nn PRIVATE texture_cli_light texture_nn_tools texture_nn texture_batch texture_warnings)
# `texture demo` finds the bundled example here (or beside an installed binary).
target_compile_definitions(texture-nn PRIVATE TEXTURE_EXAMPLES_DIR="${CMAKE_SOURCE_DIR}/examples")
# The front end lists texture-nn's commands in its --help from cli/network_commands.h, so it
# builds and links without texture-nn.
add_executable(texture "${CMAKE_SOURCE_DIR}/src/cli/front_end.cpp")
target_link_libraries(texture PRIVATE texture_cli_light texture_warnings)
include(cmake/library.cmake)
install(DIRECTORY examples/ DESTINATION share/texture/examples)
install(TARGETS texture texture-nn RUNTIME DESTINATION bin)
get_property(texture_layer_table GLOBAL PROPERTY TEXTURE_LAYER_TABLE)
get_property(texture_modules GLOBAL PROPERTY TEXTURE_MODULES)
file(WRITE "${CMAKE_BINARY_DIR}/layers.cmake" "${texture_layer_table}set(LAYER_MODULES \"${texture_modules}\")\n")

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
# The Blender add-on (texture_cpp.zip beside `texture`) and its tests: blender/CMakeLists.txt.
add_subdirectory(blender)
