# Fuzz targets. With OTRACK_FUZZ=ON (clang; scripts/fuzz sets it up) each is a libFuzzer
# program under ASan + UBSan. Otherwise each is a replay program, and the suite runs it over
# tests/fuzz/corpus/<target>/: the seeds and every input a fuzzing run found a fault with.
option(OTRACK_FUZZ "build the fuzz targets for libFuzzer (clang)" OFF)
set(otrack_fuzz_targets fuzz_camera_yaml fuzz_tool_yaml fuzz_tum fuzz_ros_camera_info fuzz_frames)
foreach(target ${otrack_fuzz_targets})
  if(OTRACK_FUZZ)
    add_executable(${target} ${target}.cpp)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${target} ${target}.cpp replay_main.cpp)
    add_test(NAME "${target}: its corpus and the faults fuzzing found" COMMAND ${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
    # The corpus holds inputs that hung OpenCV: a regression must fail, not stall the suite.
    set_tests_properties("${target}: its corpus and the faults fuzzing found" PROPERTIES TIMEOUT 120)
  endif()
  target_link_libraries(${target} PRIVATE otrack::compiled otrack_warnings)
endforeach()
if(TARGET otrack::apriltag)
  target_link_libraries(fuzz_frames PRIVATE otrack::apriltag)
  target_compile_definitions(fuzz_frames PRIVATE OTRACK_FUZZ_APRILTAG)
endif()
