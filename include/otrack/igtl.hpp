#pragma once
// Streaming poses over OpenIGTLink (3D Slicer, PLUS) with libopenigtlink: link the
// otrack::igtl CMake target. See docs/igtl.md.

#include <otrack/igtl/device_names.hpp>
#include <otrack/igtl/igtl_connection.hpp>
#include <otrack/igtl/igtl_messages.hpp>
#include <otrack/igtl/igtl_sink.hpp>
