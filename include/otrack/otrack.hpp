#pragma once
// otrack: the umbrella header. Include this, or one family header.

#include <otrack/calib.hpp>
#include <otrack/core.hpp>
#include <otrack/io.hpp>
#include <otrack/markers.hpp>
#include <otrack/methods.hpp>
#include <otrack/sources.hpp>
#include <otrack/threshold.hpp>
