# The library's public face (include/texture/texture.h, docs/LIBRARY.md), installed with a CMake
# package: find_package(texture CONFIG) gives texture::geometry (meshes, atlas, rendering,
# coverage; no libtorch). It is a shared library that links the layers' static libraries
# privately and exports only the API's symbols (TEXTURE_API; the layers' by --exclude-libs), so a program needs the
# header and the .so, none of the layers' headers or dependencies.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

file(GLOB texture_api_sources CONFIGURE_DEPENDS "${CMAKE_SOURCE_DIR}/src/api/*.cpp")
set(texture_api_deps texture_io texture_atlas texture_render)
texture_record_layer(api api "${texture_api_sources}" "${texture_api_deps}" FALSE)
texture_module_headers(api "" "" texture_api_headers)
texture_layer_root(api api "${texture_api_headers}" texture_api_root)

add_library(texture_geometry_library SHARED ${texture_api_sources})
target_include_directories(texture_geometry_library
                           PUBLIC "$<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>"
                                  "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>"
                           PRIVATE "${texture_api_root}")
target_link_libraries(texture_geometry_library PRIVATE ${texture_api_deps} texture_warnings)
target_link_options(texture_geometry_library PRIVATE "LINKER:--exclude-libs,ALL")
target_compile_features(texture_geometry_library PUBLIC cxx_std_17)
set_target_properties(texture_geometry_library PROPERTIES
  OUTPUT_NAME texture_geometry EXPORT_NAME geometry
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
add_library(texture::geometry ALIAS texture_geometry_library)

install(TARGETS texture_geometry_library EXPORT textureTargets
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
