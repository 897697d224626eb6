#pragma once
// ArUco markers from a frame, over OpenCV 4.6's cv::aruco::detectMarkers: only the ids the
// tool defines are kept, and once the tool is tracked only its predicted image region is
// searched.
//
// - Search window (search_window.hpp): the tool's markers' region predicted from the
//   feedback (process(frame, predictor): in a pipeline, the filter or pose stage after it). Detection there
//   gives the full frame's corners, as every step of the detector is local, as long as the marker keeps a few
//   pixels from the window's border. For `subpix` and `edges` the window is searched on a copy shrunk for the
//   predicted marker size (OpenCV's ArUco 3 mode) and cornerSubPix places the corners on the full-resolution
//   window with the default mode's settings.
// - Full frame (a cold start, or the window found nothing): `FullFrame::aruco3_then_standard`
//   (the default) is OpenCV's ArUco 3 mode first (a frame shrunk for the smallest marker
//   expected, corners refined at full resolution: they match the default mode's to
//   0.006 px in bench_aruco), then OpenCV's default mode whenever ArUco 3 found fewer of the
//   tool's markers than the tool has. ArUco 3 alone misses real markers that the default
//   mode finds, at any share (OpenCV's tutorial photographs: tests/test_real_images.cpp),
//   so the fallback is what makes the cold start's recall the default mode's. `aruco3`
//   alone and `standard` alone are there to compare; `decimated` finds candidates on a
//   frame shrunk by `decimation`, then runs the default detector in a window around each
//   (exact on rendered frames, slower than aruco3 as measured).
//
// Allocation: OpenCV's detectMarkers allocates internally (its candidate lists, the grey
// and thresholded images); that is accepted. otrack's own buffers are kept in the stage
// and its output is a fixed-capacity set.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <vector>

#include <opencv2/aruco.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <otrack/core/camera.hpp>
#include <otrack/core/concepts.hpp>
#include <otrack/core/config.hpp>
#include <otrack/core/parameters.hpp>
#include <otrack/core/prediction.hpp>
#include <otrack/core/tool.hpp>
#include <otrack/io/aruco_dictionary.hpp>
#include <otrack/planar/edge_refine.hpp>
#include <otrack/planar/marker_observations.hpp>
#include <otrack/planar/search_window.hpp>

namespace otrack {

// none, subpix, contour: OpenCV's own (CORNER_REFINE_*). edges: cornerSubPix, then the
// corners from lines fitted to the square's edges (edge_refine.hpp), free of its bias.
enum class CornerRefinement : std::uint8_t { none, subpix, contour, edges };
enum class FullFrame : std::uint8_t { standard, aruco3, aruco3_then_standard, decimated };

struct ArucoExtractOptions {
  CornerRefinement refinement = CornerRefinement::edges;
  EdgeRefineOptions edges;  // CornerRefinement::edges
  // cornerSubPix's default stop (a step under 0.1 px) would leave corners that coarse.
  double subpix_min_accuracy = 0.005;
  int subpix_max_iterations = 100;
  int subpix_window = 5;
  bool search_windows = true;
  double window_margin_px = 20.0;  // around the predicted corners
  double window_guard_px = 14.0;   // a corner found closer to the window's border: search the frame
  double motion_margin = 1.0;      // times the corners' predicted motion since the last pose
  double max_window_share = 0.5;   // a window covering more of the frame: search the frame
  // In a window the marker's scale is known, so one adaptive-threshold scale (OpenCV tries
  // 3, 13 and 23 px) finds its border; the threshold only seeds the corners, cornerSubPix
  // (and the edge fit) place them, so they do not change.
  int window_threshold_px = 13;  // 0: OpenCV's scales
  // In a window the marker's size is predicted too, so (for `subpix` and `edges`) OpenCV's
  // ArUco 3 mode searches a copy of the window shrunk for it, and cornerSubPix then places
  // the corners on the full-resolution window with the default mode's settings (so they
  // agree with it: bench_aruco).
  bool window_aruco3 = true;
  FullFrame full_frame = FullFrame::aruco3_then_standard;
  // ArUco 3 mode: the smallest marker expected, as a share of the frame's larger side
  // (OpenCV's minMarkerLengthRatioOriginalImg; 0 would threshold the full frame, no faster).
  float aruco3_min_marker_share = 0.05f;
  int decimation = 3;              // FullFrame::decimated: shrink factor of the candidate search
  double refine_margin_px = 16.0;  // FullFrame::decimated: window around each candidate
};

class ArucoExtract {
 public:
  ArucoExtract(const Tool& tool, const CameraModel& camera, ArucoExtractOptions options = {});

  [[nodiscard]] const ArucoExtractOptions& options() const { return options_; }
  // The detector parameters used at full resolution (tune them here).
  [[nodiscard]] cv::aruco::DetectorParameters& detector_parameters() { return *fine_; }

  // Parameters by name (core/parameters.hpp): markers.search_windows, ...
  static constexpr std::string_view stage_name = "markers";
  static constexpr auto parameters() {
    using A = ArucoExtract;
    return std::tuple{
        param<A>("search_windows", [](A& a) -> bool& { return a.options_.search_windows; }, {0, 1},
                 "while tracked, search a window around the predicted markers (false: every frame whole)"),
        param<A>("window_margin_px", [](A& a) -> double& { return a.options_.window_margin_px; }, {0.0, 1000.0},
                 "around the predicted corners (px)"),
        param<A>("window_guard_px", [](A& a) -> double& { return a.options_.window_guard_px; }, {0.0, 1000.0},
                 "a corner found closer to the window's border: search the frame (px)"),
        param<A>("motion_margin", [](A& a) -> double& { return a.options_.motion_margin; }, {0.0, 100.0},
                 "window grown by this many times the corners' predicted motion"),
        param<A>("max_window_share", [](A& a) -> double& { return a.options_.max_window_share; }, {0.0, 1.0},
                 "a window covering more of the frame: search the frame"),
        param<A>("subpix_window", [](A& a) -> int& { return a.options_.subpix_window; }, {1, 50},
                 "cornerSubPix half window (px)")};
  }

  // Counters since construction: frames answered from a window, from the full frame, and
  // full-frame searches that fell back from ArUco 3 to the default mode.
  [[nodiscard]] std::size_t window_frames() const { return window_frames_; }
  [[nodiscard]] std::size_t full_frames() const { return full_frames_; }
  [[nodiscard]] std::size_t fallback_frames() const { return fallback_frames_; }
  // The last window searched (empty when the full frame was).
  [[nodiscard]] const cv::Rect& last_window() const { return window_.rect(); }

  // Without feedback: every frame searched whole (a cold start).
  template <PixelFormat F>
  requires(std::is_same_v<F, Bgr8> || std::is_same_v<F, Gray8>) MarkerObservations
      process(const Frame<F>& frame) {
    return search(frame, std::optional<PosePrediction>{});
  }
  // With feedback: the window around the predicted markers, else the whole frame.
  template <PixelFormat F, Predictor P>
  requires(std::is_same_v<F, Bgr8> || std::is_same_v<F, Gray8>) MarkerObservations
      process(const Frame<F>& frame, const P& predictor) {
    return search(frame, options_.search_windows ? predictor.predict(frame.stamp.timestamp) : std::nullopt);
  }

  // The full-frame search alone (a cold start), whatever the state predicts.
  template <PixelFormat F>
  MarkerObservations process_full(const Frame<F>& frame) {
    MarkerObservations out;
    out.stamp = frame.stamp;
    if (frame.image.empty()) return out;
    const cv::Mat image = frame.image.mat();
    detect_full(image, out);
    refine_edges(image, out);
    return out;
  }

 private:
  template <PixelFormat F>
  MarkerObservations search(const Frame<F>& frame, const std::optional<PosePrediction>& prediction) {
    MarkerObservations out;
    out.stamp = frame.stamp;
    if (frame.image.empty()) return out;
    const cv::Mat image = frame.image.mat();
    if (prediction && window_.predict(*prediction, camera_, image.size())) {
      // The window, then (when the tool moved more than predicted) the window grown by
      // half its size, then the full frame.
      for (int attempt = 0; attempt < 2; ++attempt) {
        if (attempt == 1 && !window_.grow()) break;
        const cv::Rect roi = window_.rect();
        if (shrunk_window_)  // the marker about 85 px a side in the searched copy
          in_shrunk_window_->minMarkerLengthRatioOriginalImg = static_cast<float>(
              std::clamp(0.25 * window_.shortest_side() / std::max(roi.width, roi.height), 0.0, 1.0));
        detect_in(image, roi, shrunk_window_ ? in_shrunk_window_ : in_window_, out);
        if (shrunk_window_ && (out.markers.size() < window_.facing_markers() || !subpix_in(roi, out))) {
          // A marker facing the camera missed in the shrunk copy, or a corner far from
          // where the copy put it (cornerSubPix may have found a bit's corner): search the
          // window at full resolution instead.
          out = MarkerObservations{};
          out.stamp = frame.stamp;
          detect_in(image, roi, in_window_, out);
        }
        // cornerSubPix's window must stay inside the searched one, too.
        if (!out.markers.empty() && !window_.near_border(out, 2.0 * options_.subpix_window + 4.0)) {
          out.windowed = true;
          ++window_frames_;
          refine_edges(image, out);
          return out;
        }
        out = MarkerObservations{};
        out.stamp = frame.stamp;
      }
    }
    window_.clear();
    ++full_frames_;
    detect_full(image, out);
    refine_edges(image, out);
    return out;
  }

  struct Group {
    int dictionary_id;
    cv::Ptr<cv::aruco::Dictionary> dictionary;
    std::vector<int> ids;      // the tool's ids of this dictionary
    std::vector<int> markers;  // and their indices in Tool::aruco
  };

  // cornerSubPix with the settings OpenCV's default mode uses, on the grey copy of `roi` that
  // detect_in() just made. False when a corner moved further than the shrunk copy's pixels
  // can explain.
  bool subpix_in(const cv::Rect& roi, MarkerObservations& out);

  void refine_edges(const cv::Mat& image, MarkerObservations& out) const;

  cv::Ptr<cv::aruco::DetectorParameters> make_parameters(bool aruco3) const;

  // Runs the detector on image(roi) for every dictionary, keeping the tool's ids.
  static constexpr int kMinSearchSide = kMinMarkerSearchSide;

  void detect_in(const cv::Mat& image, const cv::Rect& roi,
                 const cv::Ptr<cv::aruco::DetectorParameters>& params, MarkerObservations& out,
                 double scale = 1.0) {
    // One grey copy of the searched region, for every dictionary and for subpix_in()
    // (detectMarkers would make its own, with the same cvtColor, on every call).
    // No marker fits in a region this small, and detectMarkers asserts on a 1-pixel image.
    if (roi.width < kMinSearchSide || roi.height < kMinSearchSide) return;
    const cv::Mat view = roi.area() == image.size().area() ? image : image(roi);
    if (view.channels() == 3)
      cv::cvtColor(view, grey_, cv::COLOR_BGR2GRAY);
    else
      grey_ = view;
    for (const Group& g : groups_) {
      cv::aruco::detectMarkers(grey_, g.dictionary, found_, ids_, params);
      collect(g, roi, scale, out);
    }
  }

  void collect(const Group& g, const cv::Rect& roi, double scale, MarkerObservations& out);

  void detect_full(const cv::Mat& image, MarkerObservations& out);

  // The default mode, corners refined by cornerSubPix in a window sized for each marker,
  // as OpenCV 4.7 does (relativeCornerRefinmentWinSize): a fixed 11 px window on a 15 px
  // marker reaches across it and pulls corners onto the neighbouring squares of a ChArUco
  // board (OpenCV's screen_charuco.jpg: up to 2.7 px RMS against 0.3 px).
  void detect_fine(const cv::Mat& image, const cv::Rect& roi, MarkerObservations& out);
  // OpenCV 4.7's default: the half window, in marker modules (cells).
  static constexpr double kRelativeSubpixWindow = 0.3;

  [[nodiscard]] std::size_t group_of(int marker) const;

  CameraModel camera_;
  ArucoExtractOptions options_;
  std::vector<Group> groups_;
  std::array<int, kMaxToolMarkers> cells_{};  // black square side in cells, per marker
  cv::Ptr<cv::aruco::DetectorParameters> fine_, coarse_, in_window_, in_shrunk_window_;
  // detectMarkers' outputs and the shrunk frame, reused from frame to frame.
  std::vector<std::vector<cv::Point2f>> found_;
  std::vector<int> ids_;
  cv::Mat small_, grey_;
  std::array<cv::Point2f, 4> points_{};
  bool shrunk_window_ = false;
  bool own_subpix_ = false;
  SearchWindow window_;
  std::size_t tool_markers_ = 0;
  std::size_t window_frames_ = 0, full_frames_ = 0, fallback_frames_ = 0;
};
static_assert(MarkerExtractor<ArucoExtract, Frame<Bgr8>>);
static_assert(MarkerExtractor<ArucoExtract, Frame<Gray8>>);
static_assert(TakesFeedback<ArucoExtract, Frame<Bgr8>, detail::any_predictor>);
static_assert(!std::is_polymorphic_v<ArucoExtract>);

}  // namespace otrack

#if OTRACK_HEADER_DEFINITIONS
#include <otrack/aruco/detail/aruco_extract_impl.hpp>
#endif
