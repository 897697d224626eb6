# Small complete programs, one idea each; they double as otrack's CLI tools.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenCV 4.6 REQUIRED COMPONENTS video)

function(otrack_add_example name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE otrack::compiled otrack_warnings CLI11::CLI11 nlohmann_json::nlohmann_json ${ARGN})
endfunction()

otrack_add_example(otrack-evaluate otrack_evaluate.cpp)
otrack_add_example(otrack-track otrack_track.cpp opencv_highgui)
if(TARGET otrack::apriltag)
  target_link_libraries(otrack-track PRIVATE otrack::apriltag)
  target_compile_definitions(otrack-track PRIVATE OTRACK_HAS_APRILTAG)
endif()
if(TARGET otrack::igtl)
  target_link_libraries(otrack-track PRIVATE otrack::igtl)
  target_compile_definitions(otrack-track PRIVATE OTRACK_HAS_IGTL)
endif()
# OTRACK_BUILD_DEMO=OFF (scripts/test): the demo is left out of `all`; scripts/demo, the quick
# start's first command, builds it by name. No test runs it, and its one translation unit
# is the build's longest (79 s).
option(OTRACK_BUILD_DEMO "build otrack-demo with the rest" ON)
otrack_add_example(otrack-demo otrack_demo.cpp opencv_video)
if(NOT OTRACK_BUILD_DEMO)
  set_target_properties(otrack-demo PROPERTIES EXCLUDE_FROM_ALL ON)
endif()
# The demo times otrack against the baseline the bench keeps.
target_include_directories(otrack-demo PRIVATE ${PROJECT_SOURCE_DIR}/bench)
target_compile_options(otrack-demo PRIVATE -Wno-old-style-cast -Wno-conversion -Wno-shadow)
otrack_add_example(otrack-make-scene otrack_make_scene.cpp)
otrack_add_example(otrack-calibrate otrack_calibrate.cpp)
otrack_add_example(otrack-pivot otrack_pivot.cpp)
# Methods side by side, with plots; it times otrack against the baseline the bench keeps.
otrack_add_example(otrack-bench otrack_bench.cpp opencv_video opencv_highgui opencv_videoio)
target_include_directories(otrack-bench PRIVATE ${PROJECT_SOURCE_DIR}/bench)
target_compile_options(otrack-bench PRIVATE -Wno-old-style-cast -Wno-conversion -Wno-shadow)
if(TARGET otrack::apriltag)
  target_link_libraries(otrack-bench PRIVATE otrack::apriltag)
  target_compile_definitions(otrack-bench PRIVATE OTRACK_HAS_APRILTAG)
endif()
# The demo writes an overlay image (otrack/viz/overlay.hpp: highgui for a window).
target_link_libraries(otrack-demo PRIVATE opencv_highgui opencv_videoio)
otrack_add_example(otrack-marker otrack_marker.cpp)
otrack_add_example(otrack-train-detector otrack_train_detector.cpp)
otrack_add_example(otrack-track-box otrack_track_box.cpp)
# Tools whose own speed is not the point (they evaluate, calibrate, write scenes) build at
# -O2: a third less compile time than -O3. otrack-track, otrack-demo and otrack-bench, which
# track and time, stay at the build type's level.
foreach(tool otrack-evaluate otrack-make-scene otrack-calibrate otrack-pivot otrack-marker otrack-train-detector
            otrack-track-box)
  target_compile_options(${tool} PRIVATE -O2)
endforeach()

# ROS 1: the node and the bag tool (C++17, otrack::ros) on otrack's trackers, which are
# compiled once, as C++20, in otrack_ros_tracker (otrack/ros/tracker_bridge.hpp).
if(TARGET otrack::ros)
  add_library(otrack_ros_tracker STATIC ros_tracker_bridge.cpp)
  target_link_libraries(otrack_ros_tracker PRIVATE otrack::compiled otrack_warnings)
  if(TARGET otrack::apriltag)
    target_link_libraries(otrack_ros_tracker PRIVATE otrack::apriltag)
    target_compile_definitions(otrack_ros_tracker PRIVATE OTRACK_HAS_APRILTAG)
  endif()
  foreach(tool otrack-ros-node otrack-ros-bag otrack-ros-rig)
    string(REPLACE "-" "_" source ${tool})
    add_executable(${tool} ${source}.cpp)
    target_link_libraries(${tool} PRIVATE otrack_ros_tracker otrack::ros otrack_warnings)
  endforeach()
  target_link_libraries(otrack-ros-bag PRIVATE CLI11::CLI11)
  target_link_libraries(otrack-ros-rig PRIVATE CLI11::CLI11)
  # -O2: a frame's cost there is ROS's serialisation and hops, tens of times the tracking's
  # (docs/results.md, ROS 1); a third less to compile.
  foreach(target otrack_ros_tracker otrack-ros-node otrack-ros-bag otrack-ros-rig)
    target_compile_options(${target} PRIVATE -O2)
  endforeach()
endif()

# otrack-visp-track: ViSP's model-based trackers on a recording, the peer that otrack's
# markerless edge tracker is compared against (OTRACK_HAS_VISP: the top CMakeLists.txt).
# C++17, and so none of otrack's headers: ViSP 3.5's are not valid C++20.
if(OTRACK_HAS_VISP)
  add_executable(otrack-visp-track otrack_visp_track.cpp)
  set_target_properties(otrack-visp-track PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
  target_include_directories(otrack-visp-track SYSTEM PRIVATE ${OTRACK_VISP_INCLUDE_DIR})
  target_link_libraries(otrack-visp-track PRIVATE otrack_warnings CLI11::CLI11 Eigen3::Eigen ${OTRACK_VISP_LIBRARIES}
                        opencv_core opencv_imgcodecs opencv_videoio)
endif()
