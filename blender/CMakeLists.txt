# The Blender add-on (blender/texture_cpp/, issue 25): texture_cpp.zip beside the `texture`
# binary (Blender: Preferences > Add-ons > Install from disk), installed by `cmake --install`
# into share/texture/blender/. The zip records the binary it belongs to (binary_path.txt), so
# the add-on finds it without settings. Its tests run in real headless Blenders (tests/blender/).
file(GLOB texture_blender_files CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/texture_cpp/*.py"
     "${CMAKE_CURRENT_SOURCE_DIR}/texture_cpp/*.toml")
set(texture_blender_package "${CMAKE_CURRENT_SOURCE_DIR}/package.cmake")
# OUTPUT may not name a target's file: the folder `texture` is built in (the top build folder
# unless a RUNTIME_OUTPUT_DIRECTORY moves it).
get_target_property(texture_blender_zip_dir texture RUNTIME_OUTPUT_DIRECTORY)
if(NOT texture_blender_zip_dir)
  get_target_property(texture_blender_zip_dir texture BINARY_DIR)
endif()
set(texture_blender_zip "${texture_blender_zip_dir}/texture_cpp.zip")
add_custom_command(OUTPUT "${texture_blender_zip}"
                   COMMAND ${CMAKE_COMMAND} -DADDON_DIR=${CMAKE_CURRENT_SOURCE_DIR}/texture_cpp
                           -DBINARY=$<TARGET_FILE:texture> -DSTAGE=${CMAKE_CURRENT_BINARY_DIR}/stage
                           -DZIP=${texture_blender_zip} -P ${texture_blender_package}
                   DEPENDS ${texture_blender_files} ${texture_blender_package}
                   COMMENT "Packing the Blender add-on texture_cpp.zip" VERBATIM)
add_custom_target(texture_blender_addon ALL DEPENDS "${texture_blender_zip}")
install(CODE "execute_process(COMMAND \"${CMAKE_COMMAND}\" -DADDON_DIR=${CMAKE_CURRENT_SOURCE_DIR}/texture_cpp
                -DBINARY=\${CMAKE_INSTALL_PREFIX}/bin/texture -DSTAGE=${CMAKE_CURRENT_BINARY_DIR}/install-stage
                \"-DZIP=\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/share/texture/blender/texture_cpp.zip\"
                -P ${texture_blender_package} COMMAND_ERROR_IS_FATAL ANY)
              message(STATUS \"Installing: \$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/share/texture/blender/texture_cpp.zip\")")

if(TEXTURE_BUILD_TESTS)
  # One test per Blender: Debian's `blender` (3.4) and PyPI's `bpy` module (the newest;
  # scripts/install-deps.sh puts it in .tools/bpy). Skipped with the reason when missing, failed
  # under CI=true (the runner's exit code 77 is ctest's skip).
  foreach(kind blender bpy)
    add_test(NAME blender_addon_${kind}
             COMMAND bash ${CMAKE_SOURCE_DIR}/tests/blender/run_blender_test.sh ${kind}
                     $<TARGET_FILE:texture> ${texture_blender_zip}
                     ${CMAKE_BINARY_DIR}/test-tmp/blender_addon_${kind})
    set_tests_properties(blender_addon_${kind} PROPERTIES LABELS blender SKIP_RETURN_CODE 77 TIMEOUT 900
                         ENVIRONMENT "TEXTURE_SOURCE_DIR=${CMAKE_SOURCE_DIR};OMP_WAIT_POLICY=PASSIVE")
  endforeach()
  # Blender 4.2+ installs the same zip as an extension (blender_manifest.toml).
  add_test(NAME blender_extension_bpy
           COMMAND bash ${CMAKE_SOURCE_DIR}/tests/blender/run_blender_test.sh bpy $<TARGET_FILE:texture>
                   ${texture_blender_zip} ${CMAKE_BINARY_DIR}/test-tmp/blender_extension_bpy extension_test.py)
  set_tests_properties(blender_extension_bpy PROPERTIES LABELS blender SKIP_RETURN_CODE 77 TIMEOUT 600
                       ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
endif()
