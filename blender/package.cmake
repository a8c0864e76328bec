# cmake -DADDON_DIR=... -DBINARY=... -DSTAGE=... -DZIP=... -P package.cmake: the add-on folder
# with binary_path.txt (the `texture` it belongs to), zipped as texture_cpp/ into ZIP.
file(REMOVE_RECURSE "${STAGE}")
file(MAKE_DIRECTORY "${STAGE}/texture_cpp")
file(GLOB files "${ADDON_DIR}/*.py" "${ADDON_DIR}/*.toml")
file(COPY ${files} DESTINATION "${STAGE}/texture_cpp")
file(WRITE "${STAGE}/texture_cpp/binary_path.txt" "${BINARY}\n")
get_filename_component(zip_dir "${ZIP}" DIRECTORY)
file(MAKE_DIRECTORY "${zip_dir}")
execute_process(COMMAND "${CMAKE_COMMAND}" -E tar cf "${ZIP}.tmp" --format=zip --mtime=2026-01-01 texture_cpp
                WORKING_DIRECTORY "${STAGE}" COMMAND_ERROR_IS_FATAL ANY)
file(RENAME "${ZIP}.tmp" "${ZIP}")
