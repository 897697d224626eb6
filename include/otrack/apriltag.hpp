#pragma once
// AprilTag extraction over libapriltag, for the planar-marker method (PlanarPose, search
// windows): link the otrack::apriltag CMake target. See docs/aruco.md.

#include <otrack/apriltag/apriltag_extract.hpp>
#include <otrack/apriltag/apriltag_method.hpp>
#include <otrack/aruco.hpp>
