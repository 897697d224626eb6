#pragma once
// Marker extraction stages.

#include <otrack/markers/blobs.hpp>
#include <otrack/markers/color_blobs.hpp>
#include <otrack/markers/sphere_windows.hpp>
