# The library's public face (include/texture/texture.h, docs/LIBRARY.md), installed with a CMake
# package: find_package(texture CONFIG) gives texture::geometry (meshes, atlas, rendering,
# coverage; no libtorch) and texture::texture (all, painting too). Each is a shared library that
# links the layers' static libraries privately and exports only the API's symbols (TEXTURE_API;
# the layers' are hidden by --exclude-libs), so a program needs the header and the .so, none of
# the layers' headers or dependencies.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# texture_api_library(TARGET OUTPUT_NAME EXPORT_NAME SOURCES... DEPS ...): one shared library
# of the API over the layers in DEPS.
function(texture_api_library target output export)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${target} SHARED ${A_SOURCES})
  target_include_directories(${target}
                             PUBLIC "$<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>"
                                    "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>"
                             PRIVATE "${texture_api_root}")
  target_link_libraries(${target} PRIVATE ${A_DEPS} texture_warnings)
  target_link_options(${target} PRIVATE "LINKER:--exclude-libs,ALL")
  target_compile_features(${target} PUBLIC cxx_std_17)
  set_target_properties(${target} PROPERTIES
    OUTPUT_NAME ${output} EXPORT_NAME ${export}
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
  add_library(texture::${export} ALIAS ${target})
endfunction()

set(texture_api_geometry_sources "${CMAKE_SOURCE_DIR}/src/api/mesh_api.cpp" "${CMAKE_SOURCE_DIR}/src/api/render_api.cpp")
set(texture_api_geometry_deps texture_io texture_atlas texture_render)
set(texture_api_paint_deps texture_nn texture_models)
set(texture_api_paint_sources "${CMAKE_SOURCE_DIR}/src/api/paint_api.cpp" "${CMAKE_SOURCE_DIR}/src/api/learn_api.cpp")
texture_module_headers(api "" "" texture_api_headers)
texture_layer_root(api api "${texture_api_headers}" texture_api_root)
texture_record_layer(api api "${texture_api_geometry_sources};${texture_api_paint_sources}"
                     "${texture_api_geometry_deps};${texture_api_paint_deps}" TRUE)
# texture::geometry (libtexture_geometry.so): meshes, atlas, rendering, coverage; no libtorch.
texture_api_library(texture_geometry_library texture_geometry geometry
                    SOURCES ${texture_api_geometry_sources} DEPS ${texture_api_geometry_deps})
# texture::texture (libtexture.so): all of it, painting too (links libtorch).
texture_api_library(texture_library texture texture
                    SOURCES ${texture_api_geometry_sources} ${texture_api_paint_sources}
                    DEPS ${texture_api_geometry_deps} ${texture_api_paint_deps})

install(TARGETS texture_geometry_library texture_library EXPORT textureTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES "${CMAKE_SOURCE_DIR}/include/texture/texture.h" DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/texture)
install(EXPORT textureTargets NAMESPACE texture:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/texture)
configure_package_config_file("${CMAKE_SOURCE_DIR}/cmake/textureConfig.cmake.in"
                              "${CMAKE_BINARY_DIR}/textureConfig.cmake"
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/texture)
write_basic_package_version_file("${CMAKE_BINARY_DIR}/textureConfigVersion.cmake"
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_BINARY_DIR}/textureConfig.cmake" "${CMAKE_BINARY_DIR}/textureConfigVersion.cmake"
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/texture)
