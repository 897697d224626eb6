#pragma once
// The planar-marker pieces shared by every square-marker detector (ArUco in otrack/aruco.hpp,
// AprilTag in otrack/apriltag.hpp): marker observations, edge-fitted corners, search windows
// from a prediction, the last poses as a predictor, and the flip-free pose. See docs/aruco.md.

#include <otrack/planar/edge_refine.hpp>
#include <otrack/planar/marker_observations.hpp>
#include <otrack/planar/planar_pose.hpp>
#include <otrack/planar/search_window.hpp>
#include <otrack/planar/track_state.hpp>
