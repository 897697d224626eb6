#pragma once
// The stage model, the pipeline and the core value types.

#include <otrack/core/camera.hpp>
#include <otrack/core/concepts.hpp>
#include <otrack/core/frame.hpp>
#include <otrack/core/image.hpp>
#include <otrack/core/observations.hpp>
#include <otrack/core/parameters.hpp>
#include <otrack/core/pipeline.hpp>
#include <otrack/core/pipeline_menu.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/core/static_vector.hpp>
#include <otrack/core/tool.hpp>
