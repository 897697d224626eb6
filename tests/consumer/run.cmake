# Installs otrack from the build tree into a fresh prefix, then configures, builds and runs
# the consumer project against it. -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=...
# CXX_FLAGS and LINKER_FLAGS are the build's own, so that a sanitizer build's installed
# library is linked into a consumer built the same way.
file(REMOVE_RECURSE "${WORK_DIR}")
function(run)
  execute_process(COMMAND ${ARGV} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed: ${ARGV}\n${out}\n${err}")
  endif()
  message(STATUS "${out}")
endfunction()
run(${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${WORK_DIR}/prefix")
# Every header of the source tree is installed (the consumer includes only a few of them).
file(GLOB_RECURSE source_headers RELATIVE "${SOURCE_DIR}/../../include" "${SOURCE_DIR}/../../include/otrack/*.hpp")
file(GLOB_RECURSE installed_headers RELATIVE "${WORK_DIR}/prefix/include" "${WORK_DIR}/prefix/include/otrack/*.hpp")
list(SORT source_headers)
list(SORT installed_headers)
if(NOT source_headers STREQUAL installed_headers)
  list(REMOVE_ITEM source_headers ${installed_headers})
  message(FATAL_ERROR "headers not installed: ${source_headers}")
endif()
list(LENGTH installed_headers count)
message(STATUS "${count} headers installed")
run(${CMAKE_COMMAND} -S "${SOURCE_DIR}" -B "${WORK_DIR}/build" -DCMAKE_BUILD_TYPE=Release
    "-DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix"
    "-DCMAKE_CXX_FLAGS=${CXX_FLAGS}" "-DCMAKE_EXE_LINKER_FLAGS=${LINKER_FLAGS}")
run(${CMAKE_COMMAND} --build "${WORK_DIR}/build")
run("${WORK_DIR}/build/consumer")
run("${WORK_DIR}/build/consumer_compiled")
