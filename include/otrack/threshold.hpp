#pragma once
// Pixel classifiers, as mask stages and as fused classifiers.

#include <otrack/threshold/gray_threshold.hpp>
#include <otrack/threshold/hsv_threshold.hpp>
#include <otrack/threshold/morphology.hpp>
#include <otrack/threshold/yuv_threshold.hpp>
