cmake_minimum_required(VERSION 3.20)
project(otrack VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Header-only C++20 optical tool tracking with compile-time pipelines")

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(otrack_top_level OFF)
if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(otrack_top_level ON)
endif()
option(OTRACK_BUILD_TESTS "Build otrack's tests" ${otrack_top_level})
option(OTRACK_BUILD_EXAMPLES "Build otrack's examples (the CLI tools)" ${otrack_top_level})
option(OTRACK_BUILD_BENCH "Build otrack's benchmarks" ${otrack_top_level})

if(otrack_top_level AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d aruco)
find_package(yaml-cpp REQUIRED)
find_package(TBB REQUIRED)  # oneTBB: parallel branches (core/branches.hpp)

add_library(otrack INTERFACE)
add_library(otrack::otrack ALIAS otrack)
target_compile_features(otrack INTERFACE cxx_std_20)
target_include_directories(otrack INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Imported targets: their headers reach users as SYSTEM headers, so their warnings are not ours.
target_link_libraries(otrack INTERFACE Eigen3::Eigen yaml-cpp TBB::tbb
  opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio opencv_calib3d opencv_aruco)

# AprilTag extraction (otrack/apriltag.hpp) needs libapriltag: otrack::apriltag where found.
find_package(apriltag QUIET)
set(otrack_targets otrack)
if(apriltag_FOUND)
  add_library(otrack_apriltag INTERFACE)
  add_library(otrack::apriltag ALIAS otrack_apriltag)
  set_target_properties(otrack_apriltag PROPERTIES EXPORT_NAME apriltag)
  target_link_libraries(otrack_apriltag INTERFACE otrack apriltag::apriltag)
  list(APPEND otrack_targets otrack_apriltag)
else()
  message(STATUS "otrack: libapriltag not found (apt-get install libapriltag-dev): no otrack::apriltag")
endif()
set(OTRACK_HAS_APRILTAG ${apriltag_FOUND})

install(TARGETS ${otrack_targets} EXPORT otrackTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT otrackTargets NAMESPACE otrack:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/otrack)
configure_package_config_file(cmake/otrackConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/otrackConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/otrack)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/otrackConfigVersion.cmake
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/otrackConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/otrackConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/otrack)

# Strict warnings for otrack's own programs (never forced on consumers).
add_library(otrack_warnings INTERFACE)
target_compile_options(otrack_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Wnon-virtual-dtor
  -Wold-style-cast -Woverloaded-virtual -Wnull-dereference -Werror)

if(OTRACK_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(OTRACK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(OTRACK_BUILD_BENCH)
  add_subdirectory(bench)
endif()
