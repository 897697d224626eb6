#pragma once
// The planar-marker method with OpenCV's ArUco detector: extraction with search windows, the
// shared planar pieces (otrack/planar.hpp), and aruco_tracker. See docs/aruco.md.

#include <otrack/aruco/aruco_extract.hpp>
#include <otrack/aruco/marker_image.hpp>
#include <otrack/methods/planar_method.hpp>
#include <otrack/planar.hpp>
