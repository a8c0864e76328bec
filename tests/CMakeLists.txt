find_package(GTest REQUIRED)
include(GoogleTest)

# Test support: paths to the source tree (fixtures, checkers) and the built CLI.
add_library(texture_test_support STATIC support/test_support.cpp)
# src/ is not on its path: a test sees the layers it links (CMakeLists.txt, texture_layer_root).
target_include_directories(texture_test_support PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(texture_test_support PUBLIC GTest::gtest texture_core)
# PRIVATE: absolute paths in every test's flags would defeat ccache across checkouts.
target_compile_definitions(texture_test_support PRIVATE
  TEXTURE_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  TEXTURE_BINARY_DIR="${CMAKE_BINARY_DIR}"
  TEXTURE_CLI="$<TARGET_FILE:texture>")

# ctest runs two test processes at once on 2 cores; libgomp's default spin-wait then makes
# every OpenMP region of the tiny networks wait for a descheduled thread (a 10-view tiny paint:
# 140 s spinning, 15 s passive). Passive waiting is only for the tests: real runs keep the default.
set(TEXTURE_TEST_ENV "OMP_WAIT_POLICY=PASSIVE")

# One test executable per layer: tests/LAYER/*_test.cpp -> texture_LAYER_tests.
# LINK: the library the folder's tests cover when it is not texture_LAYER (tests/diffusion: nn).
function(texture_tests layer)
  cmake_parse_arguments(T "" "LINK" "" ${ARGN})
  if(NOT T_LINK)
    set(T_LINK texture_${layer})
  endif()
  file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*_test.cpp")
  if(NOT sources)
    return()
  endif()
  add_executable(texture_${layer}_tests ${sources})
  target_link_libraries(texture_${layer}_tests PRIVATE ${T_LINK} texture_test_support GTest::gtest_main)
  if(NOT layer MATCHES "^(core|image|geometry)$")
    target_link_libraries(texture_${layer}_tests PRIVATE texture_io)  # tests load meshes / fixtures
  endif()
  # Layers above io have tests that run the CLI (both binaries: texture hands network commands
  # to texture-nn); the bottom layers' tests never need it.
  if(NOT layer MATCHES "^(core|image|geometry)$")
    add_dependencies(texture_${layer}_tests texture texture-nn)
  endif()
  gtest_discover_tests(texture_${layer}_tests DISCOVERY_TIMEOUT 120
                       PROPERTIES TIMEOUT 900 LABELS ${layer} ENVIRONMENT "${TEXTURE_TEST_ENV}")
endfunction()

foreach(layer core image geometry io atlas render report paint models pipeline transfer)
  texture_tests(${layer})
endforeach()
# The networks (nn/diffusion/) against the reference fixtures, read by nn_tools' case files.
texture_tests(diffusion LINK texture_nn_tools)
# paint's tests also cover nn/adam (the reference's Adam solver) and its fixture runners.
target_link_libraries(texture_paint_tests PRIVATE texture_nn_tools)
# transfer's tests train with nn/training/ and paint with the result.
target_link_libraries(texture_transfer_tests PRIVATE texture_nn)
# pipeline's tests paint with the diffusion generator too (nn, above pipeline).
target_link_libraries(texture_pipeline_tests PRIVATE texture_nn)

# Each layer includes only the layers its texture_module() DEPS allow (tests/layering.cmake).
add_test(NAME layering COMMAND ${CMAKE_COMMAND} -DLAYER_TABLE=${CMAKE_BINARY_DIR}/layers.cmake
                               -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/layering.cmake)
set_tests_properties(layering PROPERTIES LABELS layering)

# The compiler keeps the layers apart: a geometry source that includes a render header does not
# compile ("No such file": render's headers are not on geometry's include path), while one that
# includes a header of a layer geometry links (image) does. Both are built only by these tests.
add_library(texture_layering_probe OBJECT EXCLUDE_FROM_ALL layering_probe/geometry_includes_render.cpp)
target_link_libraries(texture_layering_probe PRIVATE texture_geometry)
add_library(texture_layering_control OBJECT EXCLUDE_FROM_ALL layering_probe/geometry_includes_image.cpp)
target_link_libraries(texture_layering_control PRIVATE texture_geometry)
add_test(NAME layering_probe_fails
         COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target texture_layering_probe)
set_tests_properties(layering_probe_fails PROPERTIES LABELS layering
                     PASS_REGULAR_EXPRESSION "render/camera\\.h: No such file or directory")
add_test(NAME layering_probe_control_compiles
         COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target texture_layering_control)
set_tests_properties(layering_probe_control_compiles PROPERTIES LABELS layering)
# The libtorch boundary the same way: the torch-free pipeline cannot include nn's headers.
add_library(texture_layering_probe_nn OBJECT EXCLUDE_FROM_ALL layering_probe/pipeline_includes_nn.cpp)
target_link_libraries(texture_layering_probe_nn PRIVATE texture_pipeline)
add_test(NAME layering_probe_nn_fails
         COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target texture_layering_probe_nn)
set_tests_properties(layering_probe_nn_fails PROPERTIES LABELS layering
                     PASS_REGULAR_EXPRESSION "nn/diffusion_generator\\.h: No such file or directory")
# Two builds in one build folder at once would race on its ninja log.
set_tests_properties(layering_probe_fails layering_probe_control_compiles layering_probe_nn_fails
                     PROPERTIES RESOURCE_LOCK build_folder)
# The torch-free front end builds without texture-nn: nothing texture-nn is made of is an input of
# `texture` (it lists texture-nn's commands from cli/network_commands.h).
if(CMAKE_GENERATOR STREQUAL "Ninja")
  add_test(NAME front_end_builds_alone COMMAND ${CMAKE_MAKE_PROGRAM} -C ${CMAKE_BINARY_DIR} -t inputs texture)
  set_tests_properties(front_end_builds_alone PROPERTIES LABELS layering
                       FAIL_REGULAR_EXPRESSION "texture-nn|nn_binary|libtexture_(nn|nn_tools|pipeline)\\.a|libtorch")
endif()

# The public library (include/texture/texture.h) as a program uses it: the shared
# texture::geometry and the test support, no layer's headers.
add_executable(texture_api_tests api/library_api_test.cpp)
target_link_libraries(texture_api_tests PRIVATE texture::geometry texture_test_support GTest::gtest_main)
add_dependencies(texture_api_tests texture)  # `texture render` and `views`: torch-free
gtest_discover_tests(texture_api_tests DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 900 LABELS api ENVIRONMENT "${TEXTURE_TEST_ENV}")
add_executable(texture_api_paint_tests api/library_paint_test.cpp api/library_edit_learn_test.cpp)
target_link_libraries(texture_api_paint_tests PRIVATE texture::texture texture_test_support GTest::gtest_main)
add_dependencies(texture_api_paint_tests texture texture-nn)
gtest_discover_tests(texture_api_paint_tests DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 900 LABELS api ENVIRONMENT "${TEXTURE_TEST_ENV}")
# ... and as a user installs it: cmake --install, find_package, examples/api built out of tree.
add_test(NAME install_package COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/test-install.sh ${CMAKE_BINARY_DIR})
set_tests_properties(install_package PROPERTIES LABELS api RESOURCE_LOCK build_folder)

# CLI tests link the whole library (they call the `texture` binary and read its outputs).
file(GLOB cli_test_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/cli/*_test.cpp")
if(cli_test_sources)
  add_executable(texture_cli_tests ${cli_test_sources})
  target_link_libraries(texture_cli_tests PRIVATE texture_nn_tools texture_test_support GTest::gtest_main)
  target_sources(texture_cli_tests PRIVATE "${CMAKE_SOURCE_DIR}/src/cli/error_print.cpp")  # one_line_error
  target_include_directories(texture_cli_tests PRIVATE "${cli_light_root}")
  add_dependencies(texture_cli_tests texture texture-nn)
  gtest_discover_tests(texture_cli_tests DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 900 LABELS cli ENVIRONMENT "${TEXTURE_TEST_ENV}")
endif()
# batch (`texture batch`): manifest, claims, status; its CLI tests are in tests/cli.
texture_tests(batch)

# A clone with nothing beside it runs every test: no tracked file may point at the folder that
# development machines keep beside the checkout (tests/tools/self_contained.sh).
add_test(NAME self_contained COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/tools/self_contained.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(self_contained PROPERTIES LABELS self_contained SKIP_RETURN_CODE 77)
