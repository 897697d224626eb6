# Compile-failure tests: each case is a target left out of the normal build; its test
# builds it and checks that the compiler refuses it with the words the file expects.
file(GLOB cases CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src IN LISTS cases)
  get_filename_component(name ${src} NAME_WE)
  add_executable(compile_fail_${name} EXCLUDE_FROM_ALL ${src})
  target_link_libraries(compile_fail_${name} PRIVATE otrack::otrack otrack_warnings)
  add_test(NAME "compile_fail: ${name}"
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DTARGET=compile_fail_${name}
                   -DSOURCE=${src} -P ${CMAKE_CURRENT_SOURCE_DIR}/check.cmake)
  # One build at a time in the shared build tree.
  set_tests_properties("compile_fail: ${name}" PROPERTIES RESOURCE_LOCK otrack_build_tree)
endforeach()
