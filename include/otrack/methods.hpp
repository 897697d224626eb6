#pragma once
// Complete methods: the stages of one tracking method and the settings that tie them.

#include <otrack/filter/imu_filter.hpp>
#include <otrack/filter/imu_fusion.hpp>
#include <otrack/filter/kalman.hpp>
#include <otrack/methods/sphere_method.hpp>
#include <otrack/pose/sphere_pose.hpp>
