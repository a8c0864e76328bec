# Programs that use texture.cpp as a library, built against an installed package:
#   cmake --install build --prefix PREFIX
#   cmake -S examples/api -B build-examples -DCMAKE_PREFIX_PATH=PREFIX && cmake --build build-examples
cmake_minimum_required(VERSION 3.20)
project(texture_api_examples LANGUAGES CXX)

find_package(texture 0.1 CONFIG REQUIRED)

add_executable(unwrap_and_render unwrap_and_render.cpp)
target_link_libraries(unwrap_and_render PRIVATE texture::geometry)

add_executable(paint_with_progress paint_with_progress.cpp)
target_link_libraries(paint_with_progress PRIVATE texture::texture)
