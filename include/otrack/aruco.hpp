#pragma once
// The planar-marker method: ArUco extraction with search windows, flip-free pose, and the
// feedback between them. See docs/aruco.md.

#include <otrack/aruco/aruco_extract.hpp>
#include <otrack/aruco/aruco_pose.hpp>
#include <otrack/aruco/edge_refine.hpp>
#include <otrack/aruco/marker_image.hpp>
#include <otrack/aruco/marker_observations.hpp>
#include <otrack/aruco/search_window.hpp>
#include <otrack/aruco/track_state.hpp>
#include <otrack/methods/planar_method.hpp>
