#pragma once
// AprilTag markers from a frame, over Debian's libapriltag (3.3): the detector a user would
// otherwise pick, behind the same MarkerExtractor concept as ArucoExtract, so PlanarPose,
// the search windows and the overlay work with either.
//
//   auto tracker = source | otrack::AprilTagExtract{tool, camera}
//                | otrack::PlanarPose{tool, camera} | otrack::Kalman{};  // feedback: the filter's
//
// The tool file names the family the OpenCV way (formats.md: `dictionary:
// DICT_APRILTAG_36h11`; also 16h5, 25h9, 36h10): OpenCV draws these tags with the same
// bits and ids as libapriltag, so `otrack-marker` prints them. Corners are reported in
// ArUco's detection order and otrack's pixel convention (integer coordinates at pixel
// centres; libapriltag puts them at pixel corners), so the marker frame of formats.md holds.
//
// - Full frame (a cold start): libapriltag finds quads on a frame shrunk for the smallest
//   marker expected (`min_marker_share`, like OpenCV's ArUco 3 mode) and snaps their edges
//   at full resolution; 4x faster than libapriltag's defaults at 1080p (bench_aruco).
// - Search window (search_window.hpp): once tracked, the predicted region only, shrunk so
//   that the smallest predicted marker is still `window_marker_px` a side.
// - Corners: libapriltag's, then (`edge_refinement`, the default) otrack's edge fit
//   (edge_refine.hpp), which measures every side of the black square along its length.
// - Ghost markers: only codes within `max_hamming` bits (1 by default; tag36h11 codes are
//   11 bits apart) and with `min_decision_margin` are kept, and only the tool's ids.
//
// Allocation: libapriltag allocates per frame internally (its quads and detections); that
// is accepted, as for OpenCV's detector. Link otrack::apriltag (CMake) where you use this.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <vector>

#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h10.h>
#include <apriltag/tag36h11.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <otrack/planar/edge_refine.hpp>
#include <otrack/planar/marker_observations.hpp>
#include <otrack/planar/search_window.hpp>
#include <otrack/core/camera.hpp>
#include <otrack/core/concepts.hpp>
#include <otrack/core/frame.hpp>
#include <otrack/core/parameters.hpp>
#include <otrack/core/prediction.hpp>
#include <otrack/core/tool.hpp>

namespace otrack {

struct AprilTagExtractOptions {
  // Full frame: quads are searched on a frame shrunk so that the smallest marker expected
  // (this share of the frame's larger side) is still `marker_px` a side; quad_decimate
  // (1.5 or whole) overrides that when set.
  double min_marker_share = 0.05;
  double marker_px = 24.0;
  float quad_decimate = 0.0f;
  float quad_sigma = 0.0f;         // Gaussian blur before the quad search (noisy images)
  bool refine_edges = true;        // libapriltag's own edge snapping at full resolution
  double decode_sharpening = 0.25;
  int max_hamming = 1;             // bit errors corrected (libapriltag's default is 2)
  float min_decision_margin = 25.0f;
  bool edge_refinement = true;     // then otrack's edge fit (edge_refine.hpp)
  EdgeRefineOptions edges;
  int threads = 1;
  bool search_windows = true;
  SearchWindowOptions window;
  double window_marker_px = 24.0;  // in a window: shrink until the smallest predicted marker is this big
};

class AprilTagExtract {
 public:
  AprilTagExtract(const Tool& tool, const CameraModel& camera, AprilTagExtractOptions options = {})
      : camera_(camera), options_(options), detector_(apriltag_detector_create()) {
    if (tool.kind != MarkerKind::aruco || tool.aruco.empty())
      throw std::invalid_argument("otrack::AprilTagExtract: tool '" + tool.name + "' carries no planar marker");
    if (tool.aruco.size() > kMaxToolMarkers)
      throw std::invalid_argument("otrack::AprilTagExtract: tool '" + tool.name + "' has more than " +
                                  std::to_string(kMaxToolMarkers) + " markers");
    if (!detector_) throw std::runtime_error("otrack::AprilTagExtract: libapriltag could not create a detector");
    for (std::size_t i = 0; i < tool.aruco.size(); ++i) {
      const ArucoMarker& m = tool.aruco[i];
      const FamilyInfo* info = find_family(m.dictionary);
      if (info == nullptr)
        throw std::invalid_argument("otrack::AprilTagExtract: tool '" + tool.name + "' marker " + std::to_string(i) +
                                    " uses " + m.dictionary +
                                    ", which is no AprilTag family (DICT_APRILTAG_16h5, DICT_APRILTAG_25h9, "
                                    "DICT_APRILTAG_36h10, DICT_APRILTAG_36h11); use ArucoExtract for it");
      auto f = std::find_if(families_.begin(), families_.end(), [&](const Family& x) { return x.info == info; });
      if (f == families_.end()) {
        families_.push_back(Family{info, FamilyPtr(info->create(), info->destroy)});
        apriltag_detector_add_family_bits(detector_.get(), families_.back().family.get(), options_.max_hamming);
        f = families_.end() - 1;
      }
      ids_.push_back({f->family.get(), m.id, static_cast<int>(i)});
      cells_[i] = info->cells;
    }
    detector_->nthreads = std::max(1, options_.threads);
    detector_->quad_sigma = options_.quad_sigma;
    detector_->refine_edges = options_.refine_edges;
    detector_->decode_sharpening = options_.decode_sharpening;
    window_ = SearchWindow(tool, options_.window);
  }

  [[nodiscard]] const AprilTagExtractOptions& options() const { return options_; }

  // Parameters by name (core/parameters.hpp): markers.search_windows, ...
  static constexpr std::string_view stage_name = "markers";
  static constexpr auto parameters() {
    using A = AprilTagExtract;
    return std::tuple{
        param<A>("search_windows", [](A& a) -> bool& { return a.options_.search_windows; }, {0, 1},
                 "while tracked, search a window around the predicted markers (false: every frame whole)"),
        param<A>("min_marker_share", [](A& a) -> double& { return a.options_.min_marker_share; }, {0.001, 1.0},
                 "smallest marker expected, share of the frame's larger side (sets the full frame's shrink)"),
        param<A>("marker_px", [](A& a) -> double& { return a.options_.marker_px; }, {4.0, 1000.0},
                 "a side that small a marker still has in the shrunk frame (px)"),
        param<A>("quad_sigma", [](A& a) -> float& { return a.options_.quad_sigma; }, {0.0, 10.0},
                 "Gaussian blur before the quad search (noisy images; 0: none)"),
        param<A>("decode_sharpening", [](A& a) -> double& { return a.options_.decode_sharpening; }, {0.0, 10.0},
                 "libapriltag's sharpening of the decoded bits"),
        param<A>("min_decision_margin", [](A& a) -> float& { return a.options_.min_decision_margin; }, {0.0, 255.0},
                 "weakest decoding kept"),
        param<A>("edge_refinement", [](A& a) -> bool& { return a.options_.edge_refinement; }, {0, 1},
                 "fit the corners to the markers' edges after libapriltag")};
  }
  // The detector's copies of what changed.
  void parameters_changed() {
    detector_->quad_sigma = options_.quad_sigma;
    detector_->decode_sharpening = options_.decode_sharpening;
  }
  [[nodiscard]] std::size_t window_frames() const { return window_frames_; }
  [[nodiscard]] std::size_t full_frames() const { return full_frames_; }
  [[nodiscard]] const cv::Rect& last_window() const { return window_.rect(); }

  // Without feedback: every frame searched whole (a cold start).
  template <PixelFormat F>
    requires(std::is_same_v<F, Bgr8> || std::is_same_v<F, Gray8>)
  MarkerObservations process(const Frame<F>& frame) {
    return search(frame, std::optional<PosePrediction>{});
  }
  // With feedback: the window around the predicted markers, else the whole frame.
  template <PixelFormat F, Predictor P>
    requires(std::is_same_v<F, Bgr8> || std::is_same_v<F, Gray8>)
  MarkerObservations process(const Frame<F>& frame, const P& predictor) {
    return search(frame, options_.search_windows ? predictor.predict(frame.stamp.timestamp) : std::nullopt);
  }

 private:
  template <PixelFormat F>
  MarkerObservations search(const Frame<F>& frame, const std::optional<PosePrediction>& prediction) {
    MarkerObservations out;
    out.stamp = frame.stamp;
    if (frame.image.empty()) return out;
    const cv::Mat image = frame.image.mat();
    if (prediction && window_.predict(*prediction, camera_, image.size())) {
      for (int attempt = 0; attempt < 2; ++attempt) {
        if (attempt == 1 && !window_.grow()) break;
        detect(image, window_.rect(), whole_shrink(window_.shortest_side() / options_.window_marker_px), out);
        if (!out.markers.empty() && !window_.near_border(out)) {
          out.windowed = true;
          ++window_frames_;
          refine(image, out);
          return out;
        }
        out = MarkerObservations{};
        out.stamp = frame.stamp;
      }
    }
    window_.clear();
    ++full_frames_;
    const float shrink = options_.quad_decimate > 0.0f
                             ? options_.quad_decimate
                             : whole_shrink(options_.min_marker_share * std::max(image.cols, image.rows) / options_.marker_px);
    detect(image, cv::Rect(0, 0, image.cols, image.rows), shrink, out);
    refine(image, out);
    return out;
  }

  struct FamilyInfo {
    std::string_view dictionary;
    apriltag_family_t* (*create)();
    void (*destroy)(apriltag_family_t*);
    int cells;  // the black square's side in cells
  };
  static const FamilyInfo* find_family(std::string_view dictionary) {
    static constexpr std::array<FamilyInfo, 4> kFamilies{{
        {"DICT_APRILTAG_16h5", tag16h5_create, tag16h5_destroy, 6},
        {"DICT_APRILTAG_25h9", tag25h9_create, tag25h9_destroy, 7},
        {"DICT_APRILTAG_36h10", tag36h10_create, tag36h10_destroy, 8},
        {"DICT_APRILTAG_36h11", tag36h11_create, tag36h11_destroy, 8},
    }};
    for (const FamilyInfo& f : kFamilies)
      if (f.dictionary == dictionary) return &f;
    return nullptr;
  }
  using FamilyPtr = std::unique_ptr<apriltag_family_t, void (*)(apriltag_family_t*)>;
  struct Family {
    const FamilyInfo* info;
    FamilyPtr family;
  };
  struct ToolId {
    const apriltag_family_t* family;
    int id;
    int marker;  // index into Tool::aruco
  };
  struct DetectorDeleter {
    void operator()(apriltag_detector_t* d) const { apriltag_detector_destroy(d); }
  };
  struct DetectionsDeleter {
    void operator()(zarray_t* z) const { apriltag_detections_destroy(z); }
  };

  // A whole factor: libapriltag shrinks by the integer part of quad_decimate but scales the
  // corners back by the factor itself.
  static float whole_shrink(double factor) { return static_cast<float>(std::floor(std::clamp(factor, 1.0, 8.0))); }

  // libapriltag on the grey pixels of image(roi), keeping the tool's ids.
  // No tag fits in fewer than kMinSearchSide pixels (after the shrink), and libapriltag
  // crashes on an image that its shrink leaves empty: shrink less, or search nothing.
  static constexpr int kMinSearchSide = kMinMarkerSearchSide;
  void detect(const cv::Mat& image, const cv::Rect& roi, float decimate, MarkerObservations& out) {
    const int side = std::min(roi.width, roi.height);
    if (side < kMinSearchSide) return;
    decimate = std::min(decimate, std::floor(static_cast<float>(side) / kMinSearchSide));
    cv::Mat grey;
    if (image.channels() == 3) {
      cv::cvtColor(image(roi), grey_, cv::COLOR_BGR2GRAY);
      grey = grey_;
    } else {
      grey = image(roi);
    }
    detector_->quad_decimate = decimate;
    image_u8_t view{grey.cols, grey.rows, static_cast<std::int32_t>(grey.step[0]), grey.data};
    const std::unique_ptr<zarray_t, DetectionsDeleter> found(apriltag_detector_detect(detector_.get(), &view));
    if (!found) return;
    for (int j = 0; j < zarray_size(found.get()); ++j) {
      apriltag_detection_t* d = nullptr;
      zarray_get(found.get(), j, &d);
      if (d->hamming > options_.max_hamming || d->decision_margin < options_.min_decision_margin) continue;
      const auto it = std::find_if(ids_.begin(), ids_.end(), [&](const ToolId& t) { return t.family == d->family && t.id == d->id; });
      if (it == ids_.end()) {
        ++out.foreign;
        continue;
      }
      MarkerCorners mc;
      mc.id = d->id;
      mc.marker = it->marker;
      // libapriltag goes round from the tag's (+1, +1) corner; ArUco's order starts at
      // its (-1, +1) one: p = {TR, TL, BL, BR} in the image, ArUco = {TL, TR, BR, BL}.
      static constexpr std::array<int, 4> kFromAprilTag{1, 0, 3, 2};
      for (std::size_t k = 0; k < 4; ++k) {
        const double* p = d->p[kFromAprilTag[k]];
        mc.corners[k] = {p[0] - 0.5 + roi.x, p[1] - 0.5 + roi.y};
      }
      add_decoded_marker(out, mc);
    }
  }

  void refine(const cv::Mat& image, MarkerObservations& out) const {
    if (!options_.edge_refinement) return;
    for (MarkerCorners& m : out.markers)
      refine_corners_on_edges(image, camera_, cells_[static_cast<std::size_t>(m.marker)], m.corners, options_.edges);
  }

  CameraModel camera_;
  AprilTagExtractOptions options_;
  // The families outlive the detector (declared first), which unregisters them when it goes.
  std::vector<Family> families_;
  std::unique_ptr<apriltag_detector_t, DetectorDeleter> detector_;
  std::vector<ToolId> ids_;
  std::array<int, kMaxToolMarkers> cells_{};
  SearchWindow window_;
  cv::Mat grey_;  // the grey copy of a BGR frame (or window), reused
  std::size_t window_frames_ = 0, full_frames_ = 0;
};
static_assert(MarkerExtractor<AprilTagExtract, Frame<Bgr8>>);
static_assert(MarkerExtractor<AprilTagExtract, Frame<Gray8>>);
static_assert(!std::is_polymorphic_v<AprilTagExtract>);

}  // namespace otrack
