#pragma once
// The one translation unit of otrack::compiled (core/config.hpp): the definitions of the
// non-template parts that a tracker's files need not compile again and again. CMake builds
// it as libotrack_compiled; without CMake, compile one file of your own,
//
//   #define OTRACK_COMPILED
//   #define OTRACK_BUILDING_COMPILED
//   #include <otrack/compiled.hpp>
//
// and compile every other file with -DOTRACK_COMPILED.

#if !defined(OTRACK_COMPILED) || !defined(OTRACK_BUILDING_COMPILED)
#error \
    "otrack/compiled.hpp is the library's own translation unit: define OTRACK_COMPILED and OTRACK_BUILDING_COMPILED"
#endif

#include <otrack/aruco/aruco_extract.hpp>
#include <otrack/core/se3.hpp>
#include <otrack/filter/imu_filter.hpp>
#include <otrack/filter/kalman.hpp>
#include <otrack/io/camera_yaml.hpp>
#include <otrack/io/mesh_file.hpp>
#include <otrack/io/tool_yaml.hpp>
#include <otrack/planar/planar_pose.hpp>
#include <otrack/pose/sphere_pose.hpp>
#include <otrack/synth/synthetic_source.hpp>
