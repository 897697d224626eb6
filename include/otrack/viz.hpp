#pragma once
// otrack's visualisation: the live overlay (a sink), charts as images, a comparison of
// methods with its plots, and progress output. Needs opencv_highgui and opencv_videoio at
// link time (the overlay's window and video), and nlohmann/json (the comparison's JSON).

#include <otrack/viz/bar_chart.hpp>
#include <otrack/viz/comparison.hpp>
#include <otrack/viz/comparison_plots.hpp>
#include <otrack/viz/display.hpp>
#include <otrack/viz/frame_rate_trace.hpp>
#include <otrack/viz/line_chart.hpp>
#include <otrack/viz/overlay.hpp>
#include <otrack/viz/overlay_draw.hpp>
#include <otrack/viz/overlay_feed.hpp>
#include <otrack/viz/progress.hpp>
#include <otrack/viz/tuning_window.hpp>
#include <otrack/viz/write_png.hpp>
