# The layering test (ctest -R layering): every file of a layer includes only headers of the
# layers it may use, and only the TORCH layers include libtorch. Run as
#   cmake -DLAYER_TABLE=BUILD/layers.cmake -DSOURCE_DIR=SRC -P tests/layering.cmake
# LAYER_TABLE is written at configure time from the texture_module() calls of CMakeLists.txt
# (per layer: folder, sources, TORCH flag, allowed layers = its DEPS, transitively, and itself),
# so the DEPS there are the one table of allowed dependencies. A file is checked through every
# project header it includes, directly or not: what a layer can see is what it compiles.
# A header outside src/nn/ (the one network layer) must never include libtorch.
cmake_minimum_required(VERSION 3.20)
include("${LAYER_TABLE}")
set(src "${SOURCE_DIR}/src")
set(torch_include "^[ \t]*#[ \t]*include[ \t]*<(torch|ATen|c10|caffe2)/")
set(violations "")

# The include lines of FILE, read once.
function(includes_of file out)
  get_property(done GLOBAL PROPERTY "INC_DONE_${file}" SET)
  if(NOT done)
    file(STRINGS "${file}" lines REGEX "^[ \t]*#[ \t]*include")
    set_property(GLOBAL PROPERTY "INC_DONE_${file}" TRUE)
    set_property(GLOBAL PROPERTY "INC_${file}" "${lines}")
  endif()
  get_property(lines GLOBAL PROPERTY "INC_${file}")
  set(${out} "${lines}" PARENT_SCOPE)
endfunction()

function(check_file layer file)
  get_property(seen GLOBAL PROPERTY "SEEN_${layer}_${file}" SET)
  if(seen)
    return()
  endif()
  set_property(GLOBAL PROPERTY "SEEN_${layer}_${file}" TRUE)
  file(RELATIVE_PATH rel "${SOURCE_DIR}" "${file}")
  includes_of("${file}" lines)
  foreach(line IN LISTS lines)
    if(line MATCHES "${torch_include}" AND NOT LAYER_${layer}_TORCH)
      set_property(GLOBAL APPEND PROPERTY VIOLATIONS
                   "${rel}: libtorch include in the torch-free layer '${layer}': ${line}")
    endif()
    if(line MATCHES "include[ \t]*\"(([A-Za-z0-9_]+)/[^\"]+)\"")
      set(header "${CMAKE_MATCH_1}")
      set(folder "${CMAKE_MATCH_2}")
      if(IS_DIRECTORY "${src}/${folder}")
        if(NOT folder IN_LIST LAYER_${layer}_ALLOWED)
          string(REPLACE ";" " " allowed "${LAYER_${layer}_ALLOWED}")
          set_property(GLOBAL APPEND PROPERTY VIOLATIONS
                       "${rel}: layer '${layer}' includes ${header} (it may include: ${allowed})")
        elseif(EXISTS "${src}/${header}")
          check_file(${layer} "${src}/${header}")
        endif()
      endif()
    endif()
  endforeach()
endfunction()

foreach(layer IN LISTS LAYER_MODULES)
  foreach(file IN LISTS LAYER_${layer}_SOURCES)
    check_file(${layer} "${file}")
  endforeach()
endforeach()

file(GLOB_RECURSE headers "${src}/*.h")
foreach(file IN LISTS headers)
  if(file MATCHES "^${src}/nn/")
    continue()
  endif()
  includes_of("${file}" lines)
  foreach(line IN LISTS lines)
    if(line MATCHES "${torch_include}")
      file(RELATIVE_PATH rel "${SOURCE_DIR}" "${file}")
      set_property(GLOBAL APPEND PROPERTY VIOLATIONS
                   "${rel}: a header outside src/nn/ includes libtorch (use a pimpl): ${line}")
    endif()
  endforeach()
endforeach()

get_property(violations GLOBAL PROPERTY VIOLATIONS)
list(LENGTH LAYER_MODULES n)
if(violations)
  list(JOIN violations "\n  " text)
  message(FATAL_ERROR "layering violations (allowed layers: texture_module DEPS in CMakeLists.txt):\n  ${text}")
endif()
message(STATUS "layering: ${n} layers, every include allowed")
