#pragma once
// The sphere method on a rig of cameras: a whole tracker from N sources, their cameras
// (each with T_camera_rig; the first is the reference) and a tool,
//
//   std::array sources{otrack::VideoSource{"cam0/frame_%05d.png", 30, 0}, ...};
//   auto tracker = otrack::rig_sphere_tracker(otrack::RigSource{std::move(sources)}, cameras, tool,
//                                             {.range = {200, 800}, .threads = {.threads = 2}})
//                | otrack::CsvLog{"out.csv", otrack::CsvColumns::rig};
//
// which is the pipeline
//
//   rig_source | otrack::BranchArray<otrack::ColorBlobs, N> | otrack::RigSpheres<>{rig, tool}
//
// with each camera's blob bounds worked out from its own lens and the working range: per
// camera, thresholding and blob extraction fused in one pass (one per colour for spheres
// told apart by colour: markers/color_blobs.hpp), the cameras in parallel on oneTBB; the
// 3D stages once per bundle (multiview/rig_spheres.hpp). Poses are in the
// reference camera's frame; the CSV's rig columns give the cameras used, the FRE and the
// tip's expected error.

#include <array>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <otrack/core/branches.hpp>
#include <otrack/core/camera.hpp>
#include <otrack/core/pipeline.hpp>
#include <otrack/core/tool.hpp>
#include <otrack/markers/color_blobs.hpp>
#include <otrack/methods/sphere_method.hpp>
#include <otrack/methods/working_range.hpp>
#include <otrack/multiview/rig_spheres.hpp>
#include <otrack/sources/rig_source.hpp>

namespace otrack {

struct RigSphereMethodOptions {
  WorkingRange range{};
  BranchOptions threads{};     // the per-camera branches: 0 one per core, 1 one after another
  RigSpheresOptions spheres{};
  SpherePoseOptions blobs{};   // the blob shape bounds (min_roundness, min_fill, max_kurtosis)
};

// One camera's branch: its thresholds fused with its blob extractor.
using RigCameraBranch = ColorBlobs;

template <class Triangulate = SilhouetteTriangulation, Source S, std::size_t N>
auto rig_sphere_tracker(RigSource<S, N> source, const std::vector<CameraModel>& cameras, const Tool& tool,
                        RigSphereMethodOptions options = {}, Triangulate triangulate = {}) {
  if (tool.kind != MarkerKind::spheres)
    throw std::invalid_argument("otrack::rig_sphere_tracker: tool '" + tool.name + "' carries no spheres");
  if (cameras.size() != N)
    throw std::invalid_argument("otrack::rig_sphere_tracker: " + std::to_string(cameras.size()) + " cameras for " +
                                std::to_string(N) + " sources");
  options.range.check();
  SpherePoseOptions limits = options.blobs;
  limits.min_depth_mm = options.range.min_mm;
  limits.max_depth_mm = options.range.max_mm;
  BranchArray<RigCameraBranch, N> branches(RigCameraBranch{tool.spheres, sphere_blob_limits(tool, cameras[0], limits)},
                                           options.threads);
  for (std::size_t c = 1; c < N; ++c) branches.branch(c).limits() = sphere_blob_limits(tool, cameras[c], limits);
  return std::move(source) | std::move(branches) |
         RigSpheres<Triangulate>{RigGeometry{cameras}, tool, options.spheres, triangulate};
}

}  // namespace otrack
