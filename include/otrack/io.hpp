#pragma once
// otrack's file formats (formats.md): camera and tool files in, trajectories and logs out.

#include <otrack/io/errors.hpp>
#include <otrack/io/aruco_dictionary.hpp>
#include <otrack/io/camera_yaml.hpp>
#include <otrack/io/tool_yaml.hpp>
#include <otrack/io/mesh_file.hpp>
#include <otrack/io/tum_writer.hpp>
#include <otrack/io/csv_log.hpp>
#include <otrack/io/ros_camera_info.hpp>
#include <otrack/io/parameter_yaml.hpp>
