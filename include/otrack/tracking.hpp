#pragma once
// Tracking a tool's image box across frames with several experts (Product of Tracking
// Experts): KLT and dense-flow followers, marker methods and a learned HOG + SVM detector
// as detectors, their product; a marker tool's pose fused with a KLT pose on its surface
// and the filter's prediction (markers_with_klt.hpp).

#include <otrack/core/box.hpp>
#include <otrack/core/tool_box.hpp>
#include <otrack/io/box_csv.hpp>
#include <otrack/metrics/box_metrics.hpp>
#include <otrack/tracking/box_experts.hpp>
#include <otrack/tracking/box_tracker.hpp>
#include <otrack/tracking/flow_box.hpp>
#include <otrack/tracking/hog_detector.hpp>
#include <otrack/tracking/hog_model.hpp>
#include <otrack/tracking/hog_training.hpp>
#include <otrack/tracking/klt_box.hpp>
#include <otrack/tracking/marker_box_detector.hpp>
#include <otrack/tracking/markers_with_klt.hpp>
