#pragma once
// Marker extraction stages.

#include <otrack/markers/blobs.hpp>
