#pragma once
// Tools without markers: the edge model's moving edges, KLT on its surface, and the edge
// method (docs/edges.md).
#include <otrack/core/edge_model.hpp>
#include <otrack/edges/edge_method.hpp>
#include <otrack/edges/edge_pose.hpp>
#include <otrack/edges/edge_tracker.hpp>
#include <otrack/edges/edges_with_detector.hpp>
#include <otrack/edges/edges_with_markers.hpp>
#include <otrack/edges/moving_edges.hpp>
#include <otrack/edges/pose_in_box.hpp>
#include <otrack/edges/surface_klt.hpp>
#include <otrack/edges/visible_edges.hpp>
