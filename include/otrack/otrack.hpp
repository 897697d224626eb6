#pragma once
// otrack: the umbrella header for tracking — pipelines, sources, thresholds, markers, the
// sphere method and its filter, camera and tool files. The other families have their own
// headers, so that a tracker's translation unit does not pay for them (calibration alone
// doubled it: bench/measure_compile_time): otrack/calib.hpp, otrack/aruco.hpp,
// otrack/apriltag.hpp, otrack/synth.hpp, otrack/metrics.hpp, otrack/viz.hpp.

#include <otrack/core.hpp>
#include <otrack/io.hpp>
#include <otrack/markers.hpp>
#include <otrack/methods.hpp>
#include <otrack/sources.hpp>
#include <otrack/threshold.hpp>
