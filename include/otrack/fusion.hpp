#pragma once
// Fusing trackers: Product of Tracking Experts (Gaussians, boxes, poses in SE(3)).

#include <otrack/core/box.hpp>
#include <otrack/fusion/product_of_experts.hpp>
