#pragma once
// Frame sources: memory, recordings.

#include <otrack/sources/imu_csv.hpp>
#include <otrack/sources/memory_source.hpp>
#include <otrack/sources/rig_source.hpp>
#include <otrack/sources/video_source.hpp>
