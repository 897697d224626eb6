#pragma once
// otrack's synthetic scenes: rendered frames with exact ground truth, to measure accuracy.

#include <otrack/synth/imu_simulation.hpp>
#include <otrack/synth/presets.hpp>
#include <otrack/synth/scene.hpp>
#include <otrack/synth/synthetic_source.hpp>
#include <otrack/synth/trajectory.hpp>
