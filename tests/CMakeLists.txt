find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(otrack_catch_main STATIC catch_main.cpp)
target_link_libraries(otrack_catch_main PUBLIC Catch2::Catch2)
target_compile_options(otrack_catch_main PRIVATE -O0)  # Catch's runner: 23 s at -O3, and nothing in it is hot

# The settings every test is compiled with. Tests check results, not speed: -O1 compiles
# these Eigen- and OpenCV-heavy files in about half the time of -O3 and runs them fast
# enough (the benchmarks and programs stay at -O3).
add_library(otrack_test_settings INTERFACE)
target_link_libraries(otrack_test_settings INTERFACE otrack::compiled otrack_warnings Catch2::Catch2)
target_compile_definitions(otrack_test_settings INTERFACE OTRACK_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  target_compile_options(otrack_test_settings INTERFACE -O1)
endif()

# One precompiled header for every test, of the system headers they all parse (Catch2,
# Eigen, OpenCV's core and imgproc, the standard library): ~2 s of each file's compile.
# Not otrack's own headers: a PCH of otrack.hpp + synth.hpp was tried, and GCC
# re-instantiates every template its inline functions need in every file that loads it
# (~50 s each, even for a file that needs only the camera model); each test includes what
# it tests instead. One executable per test file keeps rebuilds small on a 2-core machine.
add_library(otrack_test_pch OBJECT test_pch.cpp)
target_link_libraries(otrack_test_pch PRIVATE otrack_test_settings)
target_precompile_headers(otrack_test_pch PRIVATE
  <algorithm> <array> <cmath> <cstdint> <optional> <string> <vector>
  <catch2/catch.hpp> <Eigen/Core> <Eigen/Geometry> <opencv2/core.hpp> <opencv2/imgproc.hpp>)
function(otrack_add_test name)
  # catch_discover_tests splits a test name at ';' (a CMake list), and each half then runs no
  # test and passes: refuse such names here.
  file(STRINGS ${name}.cpp split_names REGEX "TEST_CASE\\(\"[^\"]*;")
  if(split_names)
    message(FATAL_ERROR "${name}.cpp: a TEST_CASE name with ';' (ctest would run nothing for it): ${split_names}")
  endif()
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE otrack_test_settings otrack_catch_main ${ARGN})
  target_precompile_headers(${name} REUSE_FROM otrack_test_pch)
  catch_discover_tests(${name} TEST_PREFIX "${name}: " EXTRA_ARGS --warn NoTests)  # a spec that matches nothing fails
endfunction()

otrack_add_test(test_image)
otrack_add_test(test_pipeline)
otrack_add_test(test_parameters opencv_highgui)
otrack_add_test(test_branches)
otrack_add_test(test_camera)
otrack_add_test(test_allocations)
target_include_directories(test_allocations PRIVATE ${PROJECT_SOURCE_DIR}/bench)  # count_allocations.hpp
add_subdirectory(compile_fail)

# Install into a temporary prefix and build an outside project with find_package(otrack).
add_test(NAME "consumer: find_package(otrack) from an install"
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR}
                 -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_work
                 "-DCXX_FLAGS=${CMAKE_CXX_FLAGS}" "-DLINKER_FLAGS=${CMAKE_EXE_LINKER_FLAGS}"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)
# The longest test (it builds a project): started first, so that it does not run alone at the end.
set_tests_properties("consumer: find_package(otrack) from an install" PROPERTIES COST 1000)
otrack_add_test(test_camera_yaml)
otrack_add_test(test_tool_yaml)
otrack_add_test(test_logs)
target_include_directories(test_logs PRIVATE ${PROJECT_SOURCE_DIR}/bench)  # count_allocations.hpp
otrack_add_test(test_sphere_pose)
otrack_add_test(test_fusion)
otrack_add_test(test_box_tracking)
otrack_add_test(test_edges)
otrack_add_test(test_synth)
otrack_add_test(test_imu)
otrack_add_test(test_components)
otrack_add_test(test_ros_values)
otrack_add_test(test_synth_aruco)
otrack_add_test(test_synth_alloc)
otrack_add_test(test_calib_samples)
find_package(nlohmann_json 3 REQUIRED)
otrack_add_test(test_metrics nlohmann_json::nlohmann_json)
target_include_directories(test_metrics PRIVATE ${PROJECT_SOURCE_DIR}/bench)  # count_allocations.hpp
if(TARGET otrack-evaluate)  # the program's exit codes, run as a user would
  target_compile_definitions(test_metrics PRIVATE OTRACK_EVALUATE_EXE="$<TARGET_FILE:otrack-evaluate>")
  add_dependencies(test_metrics otrack-evaluate)
endif()
otrack_add_test(test_calib_pivot)
otrack_add_test(test_calib_synthetic)
otrack_add_test(test_calib_ros)
otrack_add_test(test_scene_files)
# Bad frames, failing sources and outputs, signals (issue 15); uses the examples' signal handler.
otrack_add_test(test_reliability)
target_include_directories(test_reliability PRIVATE ${PROJECT_SOURCE_DIR}/examples)
otrack_add_test(test_sphere_method)
otrack_add_test(test_rig)
if(TARGET otrack::apriltag)
  otrack_add_test(test_apriltag otrack::apriltag)
endif()

# The command-line tools: bad arguments get a clear error and a failing exit code.
function(otrack_expect_failure name expect)
  add_test(NAME "${name}"
           COMMAND ${CMAKE_COMMAND} "-DCOMMAND=${ARGN}" "-DEXPECT=${expect}"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_failure.cmake)
endfunction()
if(TARGET otrack-track)
  set(track $<TARGET_FILE:otrack-track>)
  set(data ${CMAKE_CURRENT_SOURCE_DIR}/data)
  otrack_expect_failure("otrack-track: no arguments" "--camera is required" ${track})
  otrack_expect_failure("otrack-track: missing camera file" "cam.yaml"
                        ${track} --camera /nonexistent/cam.yaml --tool ${data}/sphere_pointer.yaml --input x.mp4)
  otrack_expect_failure("otrack-track: bad tool file" "bad_tool.yaml:[0-9]+: key 'markers.radius'"
                        ${track} --camera ${data}/left_intrinsics.yml --tool ${data}/bad_tool.yaml --input x.mp4)
  otrack_expect_failure("otrack-track: a range with MIN >= MAX" "--range 500 200: expected 0 < MIN < MAX"
                        ${track} --camera ${data}/left_intrinsics.yml --tool ${data}/sphere_pointer.yaml --input x.mp4
                        --range 500 200)
  otrack_expect_failure("otrack-track: missing input" "/nonexistent/clip.mp4"
                        ${track} --camera ${data}/left_intrinsics.yml --tool ${data}/sphere_pointer.yaml
                        --input /nonexistent/clip.mp4)
endif()
otrack_add_test(test_threshold)
otrack_add_test(test_aruco_method)
# Real photographs of printed markers, from Debian's opencv-doc (scripts/deps installs it).
otrack_add_test(test_real_images)
# The MOTT-style baseline the demo and the benches compare against (bench/mott_baseline.hpp).
otrack_add_test(test_mott_baseline opencv_video)
target_include_directories(test_mott_baseline PRIVATE ${PROJECT_SOURCE_DIR}/bench)
target_compile_options(test_mott_baseline PRIVATE -Wno-old-style-cast -Wno-conversion -Wno-shadow)
target_compile_definitions(test_real_images PRIVATE OTRACK_OPENCV_DOC_DIR="/usr/share/doc/opencv-doc")
if(TARGET otrack-track AND TARGET otrack-make-scene AND TARGET otrack-evaluate AND TARGET otrack::apriltag)
  add_test(NAME "otrack-track: an AprilTag recording, against its ground truth"
           COMMAND ${CMAKE_COMMAND} -DMAKE_SCENE=$<TARGET_FILE:otrack-make-scene> -DTRACK=$<TARGET_FILE:otrack-track>
                   -DEVALUATE=$<TARGET_FILE:otrack-evaluate> -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/tag_recording
                   "-DSCENE_ARGS=--preset;aruco;--dictionary;DICT_APRILTAG_36h11;--marker-id;3;--frames;40"
                   "-DBOUNDS=--tip;0 -100 0;--min-matched;38;--max-tip-median;0.25;--max-tip-p95;0.6"
                   "-DTRACK_SAYS=aruco_pointer, apriltag: 40 frames"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/track_recording.cmake)
endif()
if(TARGET otrack-track AND TARGET otrack-make-scene)
  add_test(NAME "otrack-track: parameters by name (--list-params, --set, --params) and their refusals"
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/track_params.sh $<TARGET_FILE:otrack-make-scene>
                   $<TARGET_FILE:otrack-track> ${CMAKE_CURRENT_BINARY_DIR}/track_params)
  if(TARGET otrack-evaluate)
    add_test(NAME "otrack-track --imu: poses at the IMU's rate against the truth, its faults"
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/track_imu.sh $<TARGET_FILE:otrack-make-scene>
                     $<TARGET_FILE:otrack-track> $<TARGET_FILE:otrack-evaluate> ${CMAKE_CURRENT_BINARY_DIR}/track_imu)
  endif()
  add_test(NAME "otrack-track: a live camera (GStreamer's videotestsrc), recorded and replayed, and its faults"
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/track_live.sh $<TARGET_FILE:otrack-make-scene>
                   $<TARGET_FILE:otrack-track> ${CMAKE_CURRENT_BINARY_DIR}/track_live)
  add_test(NAME "otrack-track --tune: the tuning window under Xvfb, with a screenshot"
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/track_tune.sh $<TARGET_FILE:otrack-make-scene>
                   $<TARGET_FILE:otrack-track> ${CMAKE_CURRENT_BINARY_DIR}/track_tune)
  add_test(NAME "otrack-track: a truncated frame and a full disk"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/track_faults.sh $<TARGET_FILE:otrack-make-scene>
                   $<TARGET_FILE:otrack-track> ${CMAKE_CURRENT_BINARY_DIR}/track_faults)
endif()
if(TARGET otrack-track-box AND TARGET otrack-train-detector AND TARGET otrack-make-scene)
  add_test(NAME "otrack-train-detector and otrack-track-box over photographs, and their bad inputs"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/track_box.sh $<TARGET_FILE:otrack-make-scene>
                   $<TARGET_FILE:otrack-train-detector> $<TARGET_FILE:otrack-track-box> ${CMAKE_CURRENT_BINARY_DIR}/track_box)
endif()
if(TARGET otrack-track AND TARGET otrack-make-scene AND TARGET otrack-evaluate)
  add_test(NAME "otrack-track: a four-camera rig, scored, and a rig's bad inputs"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/track_rig.sh $<TARGET_FILE:otrack-make-scene>
                   $<TARGET_FILE:otrack-track> $<TARGET_FILE:otrack-evaluate> ${CMAKE_CURRENT_BINARY_DIR}/track_rig)
  set_tests_properties("otrack-track: a four-camera rig, scored, and a rig's bad inputs" PROPERTIES COST 500)
  set(visp_track "")
  if(TARGET otrack-visp-track)
    set(visp_track $<TARGET_FILE:otrack-visp-track>)
  endif()
  add_test(NAME "otrack-track: a tool without markers by its edges, beside ViSP's model-based trackers, started by a learned detector, and bad inputs"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/track_edges.sh $<TARGET_FILE:otrack-make-scene>
                   $<TARGET_FILE:otrack-track> $<TARGET_FILE:otrack-evaluate> $<TARGET_FILE:otrack-train-detector>
                   ${CMAKE_CURRENT_BINARY_DIR}/track_edges
                   ${visp_track})
  set_tests_properties("otrack-track: a tool without markers by its edges, beside ViSP's model-based trackers, started by a learned detector, and bad inputs"
                       PROPERTIES COST 800)
  add_test(NAME "otrack-track: an ArUco tool partly hidden, by ArUco with KLT on its marker (aruco-klt)"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/track_klt.sh $<TARGET_FILE:otrack-make-scene>
                   $<TARGET_FILE:otrack-track> $<TARGET_FILE:otrack-evaluate> ${CMAKE_CURRENT_BINARY_DIR}/track_klt)
  add_test(NAME "otrack-track: ViSP's real cube sequence by its edges, beside ViSP's edge-klt tracker"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/real_cube.sh $<TARGET_FILE:otrack-track> $<TARGET_FILE:otrack-evaluate>
                   ${CMAKE_CURRENT_BINARY_DIR}/real_cube ${visp_track})
  if(TARGET otrack-calibrate)
  add_test(NAME "otrack-calibrate --rig on rendered ChArUco views, then tracking with the calibrated cameras"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/calibrate_rig.sh $<TARGET_FILE:otrack-make-scene>
                   $<TARGET_FILE:otrack-calibrate> $<TARGET_FILE:otrack-track> $<TARGET_FILE:otrack-evaluate>
                   ${CMAKE_CURRENT_BINARY_DIR}/calibrate_rig)
  set_tests_properties("otrack-calibrate --rig on rendered ChArUco views, then tracking with the calibrated cameras"
                       PROPERTIES COST 600)
  endif()
endif()
# otrack-calibrate / otrack-pivot as a user runs them.
if(TARGET otrack-pivot)
  set(calib_data ${CMAKE_CURRENT_SOURCE_DIR}/data/calib)
  add_test(NAME "otrack-pivot: tip from a recorded pivot"
           COMMAND $<TARGET_FILE:otrack-pivot> --tum ${calib_data}/pivot_cone.tum)
  set_tests_properties("otrack-pivot: tip from a recorded pivot" PROPERTIES
                       PASS_REGULAR_EXPRESSION "tip: \\[1\\.5[0-9]*, -2\\.0[0-9]*, -150\\.0[0-9]*\\]|tip: \\[1\\.4[0-9]*, -1\\.9[0-9]*, -150\\.0[0-9]*\\]")
  otrack_expect_failure("otrack-pivot: refuses rotation about one axis" "least-rotated direction"
                        $<TARGET_FILE:otrack-pivot> --tum ${calib_data}/pivot_one_axis.tum)
  otrack_expect_failure("otrack-pivot: missing file" "does not exist" $<TARGET_FILE:otrack-pivot> --tum /nonexistent.tum)
endif()
if(TARGET otrack-calibrate)
  otrack_expect_failure("otrack-calibrate: no board" "give the board"
                        $<TARGET_FILE:otrack-calibrate> --images ${CMAKE_CURRENT_SOURCE_DIR}/data -o x.yaml)
  otrack_expect_failure("otrack-calibrate: no images" "no images match '/nonexistent/\\*.png'"
                        $<TARGET_FILE:otrack-calibrate> --images "/nonexistent/*.png" --chessboard 9 6 25 -o x.yaml)
  otrack_expect_failure("otrack-calibrate: bad dictionary" "unknown dictionary 'DICT_9X9'"
                        $<TARGET_FILE:otrack-calibrate> --images x --charuco 5 7 40 20 DICT_9X9 -o x.yaml)
  set(opencv_samples /usr/share/doc/opencv-doc/examples/data)
  if(EXISTS ${opencv_samples}/left01.jpg)
    add_test(NAME "otrack-calibrate: OpenCV's left images"
             COMMAND $<TARGET_FILE:otrack-calibrate> --images "${opencv_samples}/left??.jpg" --chessboard 9 6 25
                     --fix-aspect-ratio -o ${CMAKE_CURRENT_BINARY_DIR}/calib_left.yaml)
    set_tests_properties("otrack-calibrate: OpenCV's left images" PROPERTIES
                         PASS_REGULAR_EXPRESSION "rejected left02.jpg: outlier.*wrote ")
  endif()
endif()
# The overlay, the charts, the progress output; otrack-bench as a user runs it.
otrack_add_test(test_viz nlohmann_json::nlohmann_json opencv_highgui opencv_videoio)
otrack_add_test(test_viz_bench nlohmann_json::nlohmann_json)
target_compile_definitions(test_viz_bench PRIVATE OTRACK_BENCH="$<TARGET_FILE:otrack-bench>"
                                                  OTRACK_MAKE_SCENE="$<TARGET_FILE:otrack-make-scene>")
add_dependencies(test_viz_bench otrack-bench otrack-make-scene)
otrack_add_test(test_planar_pose)
if(TARGET otrack-marker)
  add_test(NAME "otrack-marker: writes a marker PNG"
           COMMAND otrack-marker --dictionary DICT_4X4_50 --id 7 --size 50 --dpi 300
                   --out ${CMAKE_CURRENT_BINARY_DIR}/otrack_marker_7.png)
  otrack_expect_failure("otrack-marker: id not in the dictionary" "is not in DICT_4X4_50"
                        $<TARGET_FILE:otrack-marker> --dictionary DICT_4X4_50 --id 99 --out x.png)
endif()
add_subdirectory(fuzz)

# OpenIGTLink streaming, checked against OpenIGTLink's own example programs (Debian's
# openigtlink-examples ships their sources; they are built here against libopenigtlink).
if(TARGET otrack_igtl)
  otrack_add_test(test_igtl otrack::igtl)
  set(igtl_examples /usr/share/doc/openigtlink-examples/examples)
  if(EXISTS ${igtl_examples}/Receiver/ReceiveServer.cxx AND EXISTS ${igtl_examples}/TrackingData/TrackingDataClient.cxx)
    foreach(peer Receiver/ReceiveServer TrackingData/TrackingDataClient)
      get_filename_component(peer_name ${peer} NAME)
      add_executable(igtl_${peer_name} ${igtl_examples}/${peer}.cxx)
      target_include_directories(igtl_${peer_name} SYSTEM PRIVATE ${OTRACK_IGTL_INCLUDE_DIR})
      target_link_libraries(igtl_${peer_name} PRIVATE ${OTRACK_IGTL_LIBRARY})
      target_compile_options(igtl_${peer_name} PRIVATE -w)  # their code, as shipped
      add_dependencies(test_igtl igtl_${peer_name})
    endforeach()
    target_compile_definitions(test_igtl PRIVATE OTRACK_IGTL_RECEIVE_SERVER="$<TARGET_FILE:igtl_ReceiveServer>"
                                                 OTRACK_IGTL_TRACKING_DATA_CLIENT="$<TARGET_FILE:igtl_TrackingDataClient>")
    if(TARGET otrack-track AND TARGET otrack-make-scene)
      add_test(NAME "otrack-track: --igtl to OpenIGTLink's ReceiveServer"
               COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/track_igtl.sh $<TARGET_FILE:otrack-make-scene>
                       $<TARGET_FILE:otrack-track> $<TARGET_FILE:igtl_ReceiveServer> ${CMAKE_CURRENT_BINARY_DIR}/track_igtl)
    endif()
  else()
    message(STATUS "otrack: openigtlink-examples not installed: test_igtl runs without OpenIGTLink's example programs")
  endif()
endif()


# ROS 1 against roscore, rosbag and rostopic on loopback (otrack::ros, where ROS 1 is installed).
if(TARGET otrack-ros-node AND TARGET otrack-ros-rig)
  add_test(NAME ros_node
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ros_node.sh $<TARGET_FILE:otrack-make-scene> $<TARGET_FILE:otrack-track>
                   $<TARGET_FILE:otrack-evaluate> $<TARGET_FILE:otrack-ros-bag> $<TARGET_FILE:otrack-ros-node>
                   $<TARGET_FILE:otrack-ros-rig> ${CMAKE_CURRENT_BINARY_DIR}/ros_node)
  add_test(NAME ros_rig
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ros_rig.sh $<TARGET_FILE:otrack-make-scene> $<TARGET_FILE:otrack-track>
                   $<TARGET_FILE:otrack-evaluate> $<TARGET_FILE:otrack-ros-rig> ${CMAKE_CURRENT_BINARY_DIR}/ros_rig)
  # Each publishes frames at 30 and 200 Hz and counts what arrives: not beside each other,
  # and first (COST), while the other core runs the short unit tests, not the heavy ones.
  set_tests_properties(ros_node ros_rig PROPERTIES TIMEOUT 300 RESOURCE_LOCK ros_rate COST 10000)
endif()
