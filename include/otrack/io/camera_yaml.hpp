#pragma once
// Camera files: OpenCV FileStorage YAML, the layout OpenCV's calibration sample writes
// (formats.md), read and written with cv::FileStorage itself so that OpenCV's tools and
// otrack agree on every file.
//
// Read: image_width, image_height, camera_matrix (alias cameraMatrix), distortion_coefficients
// (alias distCoeffs; 4, 5, 8, 12 or 14 of them as 1xN or Nx1) and, for a camera in a rig,
// rotation (3x3, or a 3x1 Rodrigues vector) with translation (3x1, mm) = T_camera_rig.
// The keys calibration programs write beside these (the sample's flags, reprojection errors,
// extrinsics per view ...) are ignored; any other key is ignored with a warning, since it may
// be a misspelt one of these. Anything wrong is a FileError naming the file, the key and the
// problem (formats.md, "What a loader refuses").

#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core/persistence.hpp>

#include <otrack/core/camera.hpp>
#include <otrack/core/config.hpp>
#include <otrack/io/errors.hpp>

namespace otrack {

// Reads a camera from an OpenCV FileStorage YAML file. Throws FileError. Warnings (unknown
// keys), worded like a FileError, go to `warnings` if given, else to stderr.
OTRACK_INLINE CameraModel load_camera(const std::filesystem::path& path,
                                      std::vector<std::string>* warnings = nullptr);

// Writes a camera as OpenCV FileStorage YAML (full double precision, so load_camera gives
// back exactly this camera). Throws FileError.
OTRACK_INLINE void save_camera(const std::filesystem::path& path, const CameraModel& camera);

// The pieces every writer of a camera file shares (save_camera, save_calibration).
namespace detail::camera_yaml {
// A FileStorage open for writing YAML at `path`, whatever its extension (formats.md promises
// YAML). Throws FileError when its directory does not exist or it cannot be opened.
OTRACK_INLINE cv::FileStorage open_for_writing(const std::filesystem::path& path);
// camera_matrix and distortion_coefficients (OpenCV's 5 zeros for a camera without).
OTRACK_INLINE void write_intrinsics(cv::FileStorage& fs, const CameraModel& camera);
// rotation and translation (T_camera_rig), unless it is the identity.
OTRACK_INLINE void write_rig_pose(cv::FileStorage& fs, const CameraModel& camera);
}  // namespace detail::camera_yaml

}  // namespace otrack

#if OTRACK_HEADER_DEFINITIONS
#include <otrack/io/detail/camera_yaml_impl.hpp>
#endif
