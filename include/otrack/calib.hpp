#pragma once
// Calibration: camera intrinsics from board images, multi-camera rig extrinsics, tool tips
// by pivoting, and the calibration file written the way OpenCV's sample writes it.

#include <otrack/calib/calibration_error.hpp>
#include <otrack/calib/board.hpp>
#include <otrack/calib/board_view.hpp>
#include <otrack/calib/board_detector.hpp>
#include <otrack/calib/board_pose.hpp>
#include <otrack/calib/intrinsics.hpp>
#include <otrack/calib/rig.hpp>
#include <otrack/calib/pivot.hpp>
#include <otrack/calib/calibration_yaml.hpp>
