#pragma once
// ArUco markers from a frame, over OpenCV 4.6's cv::aruco::detectMarkers: only the ids the
// tool defines are kept, and once the tool is tracked only its predicted image region is
// searched.
//
// - Search window (search_window.hpp): the tool's markers' region predicted from the
//   feedback (process(frame, predictor): in a pipeline, the filter or pose stage after it). Detection there gives the full frame's corners, as every step of the
//   detector is local, as long as the marker keeps a few pixels from the window's border.
//   For `subpix` and `edges` the window is searched on a copy shrunk for the predicted
//   marker size (OpenCV's ArUco 3 mode) and cornerSubPix places the corners on the
//   full-resolution window with the default mode's settings.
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
#include <type_traits>
#include <vector>

#include <opencv2/aruco.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <otrack/planar/edge_refine.hpp>
#include <otrack/planar/marker_observations.hpp>
#include <otrack/planar/search_window.hpp>
#include <otrack/core/camera.hpp>
#include <otrack/core/concepts.hpp>
#include <otrack/core/prediction.hpp>
#include <otrack/core/tool.hpp>
#include <otrack/io/aruco_dictionary.hpp>

namespace otrack {

// none, subpix, contour: OpenCV's own (CORNER_REFINE_*). edges: cornerSubPix, then the
// corners from lines fitted to the square's edges (edge_refine.hpp), free of its bias.
enum class CornerRefinement : std::uint8_t { none, subpix, contour, edges };
enum class FullFrame : std::uint8_t { standard, aruco3, aruco3_then_standard, decimated };

struct ArucoExtractOptions {
  CornerRefinement refinement = CornerRefinement::edges;
  EdgeRefineOptions edges;         // CornerRefinement::edges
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
  int window_threshold_px = 13;    // 0: OpenCV's scales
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
  ArucoExtract(const Tool& tool, const CameraModel& camera, ArucoExtractOptions options = {})
      : camera_(camera), options_(options) {
    if (tool.kind != MarkerKind::aruco || tool.aruco.empty())
      throw std::invalid_argument("otrack::ArucoExtract: tool '" + tool.name + "' carries no ArUco marker");
    if (tool.aruco.size() > kMaxToolMarkers)
      throw std::invalid_argument("otrack::ArucoExtract: tool '" + tool.name + "' has more than " +
                                  std::to_string(kMaxToolMarkers) + " markers");
    for (std::size_t i = 0; i < tool.aruco.size(); ++i) {
      const ArucoMarker& m = tool.aruco[i];
      const int dict = aruco_dictionary_id(m.dictionary);
      auto g = std::find_if(groups_.begin(), groups_.end(), [&](const Group& x) { return x.dictionary_id == dict; });
      if (g == groups_.end()) {
        groups_.push_back(Group{dict, cv::aruco::getPredefinedDictionary(dict), {}, {}});
        g = groups_.end() - 1;
      }
      g->ids.push_back(m.id);
      g->markers.push_back(static_cast<int>(i));
      cells_[i] = groups_[static_cast<std::size_t>(g - groups_.begin())].dictionary->markerSize + 2;
    }
    window_ = SearchWindow(tool, {options_.window_margin_px, options_.window_guard_px, options_.motion_margin,
                                  options_.max_window_share});
    fine_ = make_parameters(false);
    // The default-mode passes leave corners unrefined, for subpix_relative() to refine them.
    own_subpix_ = fine_->cornerRefinementMethod == cv::aruco::CORNER_REFINE_SUBPIX;
    if (own_subpix_) fine_->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE;
    in_window_ = make_parameters(false);
    if (options_.window_threshold_px > 0)
      in_window_->adaptiveThreshWinSizeMin = in_window_->adaptiveThreshWinSizeMax = options_.window_threshold_px;
    shrunk_window_ = options_.window_aruco3 && (options_.refinement == CornerRefinement::subpix ||
                                                options_.refinement == CornerRefinement::edges);
    in_shrunk_window_ = make_parameters(true);
    in_shrunk_window_->adaptiveThreshWinSizeMin = in_window_->adaptiveThreshWinSizeMin;
    in_shrunk_window_->adaptiveThreshWinSizeMax = in_window_->adaptiveThreshWinSizeMax;
    in_shrunk_window_->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE;
    coarse_ = make_parameters(options_.full_frame == FullFrame::aruco3 ||
                              options_.full_frame == FullFrame::aruco3_then_standard);
    tool_markers_ = tool.aruco.size();
    if (options_.full_frame == FullFrame::decimated) coarse_->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE;
  }

  [[nodiscard]] const ArucoExtractOptions& options() const { return options_; }
  // The detector parameters used at full resolution (tune them here).
  [[nodiscard]] cv::aruco::DetectorParameters& parameters() { return *fine_; }

  // Counters since construction: frames answered from a window, from the full frame, and
  // full-frame searches that fell back from ArUco 3 to the default mode.
  [[nodiscard]] std::size_t window_frames() const { return window_frames_; }
  [[nodiscard]] std::size_t full_frames() const { return full_frames_; }
  [[nodiscard]] std::size_t fallback_frames() const { return fallback_frames_; }
  // The last window searched (empty when the full frame was).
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
  bool subpix_in(const cv::Rect& roi, MarkerObservations& out) {
    if (out.markers.empty()) return true;
    const double copy_px = 1.0 + (std::max(roi.width, roi.height) *
                                  static_cast<double>(in_shrunk_window_->minMarkerLengthRatioOriginalImg)) /
                                     in_shrunk_window_->minSideLengthCanonicalImg;  // OpenCV's shrink, inverted
    const double limit = 1.0 + copy_px;
    const cv::TermCriteria stop(cv::TermCriteria::MAX_ITER | cv::TermCriteria::EPS, options_.subpix_max_iterations,
                                options_.subpix_min_accuracy);
    for (MarkerCorners& m : out.markers) {
      for (std::size_t k = 0; k < 4; ++k)
        points_[k] = cv::Point2f(static_cast<float>(m.corners[k].x() - roi.x), static_cast<float>(m.corners[k].y() - roi.y));
      cv::Mat pts(4, 1, CV_32FC2, points_.data());
      cv::cornerSubPix(grey_, pts, cv::Size(options_.subpix_window, options_.subpix_window), cv::Size(-1, -1), stop);
      for (std::size_t k = 0; k < 4; ++k) {
        const Eigen::Vector2d c{double{points_[k].x} + roi.x, double{points_[k].y} + roi.y};
        if ((c - m.corners[k]).norm() > limit) return false;
        m.corners[k] = c;
      }
    }
    return true;
  }

  void refine_edges(const cv::Mat& image, MarkerObservations& out) const {
    if (options_.refinement != CornerRefinement::edges) return;
    for (MarkerCorners& m : out.markers)
      refine_corners_on_edges(image, camera_, cells_[static_cast<std::size_t>(m.marker)], m.corners, options_.edges);
  }

  cv::Ptr<cv::aruco::DetectorParameters> make_parameters(bool aruco3) const {
    auto p = cv::aruco::DetectorParameters::create();
    switch (options_.refinement) {
      case CornerRefinement::none: p->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE; break;
      case CornerRefinement::edges:
      case CornerRefinement::subpix: p->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX; break;
      case CornerRefinement::contour: p->cornerRefinementMethod = cv::aruco::CORNER_REFINE_CONTOUR; break;
    }
    p->cornerRefinementMinAccuracy = options_.subpix_min_accuracy;
    p->cornerRefinementMaxIterations = options_.subpix_max_iterations;
    p->cornerRefinementWinSize = options_.subpix_window;
    p->useAruco3Detection = aruco3;
    if (aruco3) p->minMarkerLengthRatioOriginalImg = options_.aruco3_min_marker_share;
    return p;
  }

  // Runs the detector on image(roi) for every dictionary, keeping the tool's ids.
  void detect_in(const cv::Mat& image, const cv::Rect& roi, const cv::Ptr<cv::aruco::DetectorParameters>& params,
                 MarkerObservations& out, double scale = 1.0) {
    // One grey copy of the searched region, for every dictionary and for subpix_in()
    // (detectMarkers would make its own, with the same cvtColor, on every call).
    const cv::Mat view = roi.area() == image.size().area() ? image : image(roi);
    if (view.channels() == 3) cv::cvtColor(view, grey_, cv::COLOR_BGR2GRAY);
    else grey_ = view;
    for (const Group& g : groups_) {
      cv::aruco::detectMarkers(grey_, g.dictionary, found_, ids_, params);
      collect(g, roi, scale, out);
    }
  }

  void collect(const Group& g, const cv::Rect& roi, double scale, MarkerObservations& out) {
    for (std::size_t j = 0; j < ids_.size(); ++j) {
      const auto it = std::find(g.ids.begin(), g.ids.end(), ids_[j]);
      if (it == g.ids.end()) {
        ++out.foreign;
        continue;
      }
      MarkerCorners mc;
      mc.id = ids_[j];
      mc.marker = g.markers[static_cast<std::size_t>(it - g.ids.begin())];
      for (std::size_t k = 0; k < 4; ++k) {
        // Pixel centres: a corner at (x, y) of a shrunk image is at s*(x+0.5)-0.5 here.
        const cv::Point2f& c = found_[j][k];
        mc.corners[k] = {scale * (c.x + 0.5) - 0.5 + roi.x, scale * (c.y + 0.5) - 0.5 + roi.y};
      }
      add_decoded_marker(out, mc);
    }
  }

  void detect_full(const cv::Mat& image, MarkerObservations& out) {
    const cv::Rect full(0, 0, image.cols, image.rows);
    switch (options_.full_frame) {
      case FullFrame::standard: detect_fine(image, full, out); return;
      case FullFrame::aruco3: detect_in(image, full, coarse_, out); return;
      case FullFrame::aruco3_then_standard:
        detect_in(image, full, coarse_, out);
        if (out.markers.size() < tool_markers_) {
          const Stamp stamp = out.stamp;
          out = MarkerObservations{};
          out.stamp = stamp;
          ++fallback_frames_;
          detect_fine(image, full, out);
        }
        return;
      case FullFrame::decimated:
        if (options_.decimation <= 1) {
          detect_fine(image, full, out);
          return;
        }
        break;
    }
    // Candidates on the shrunk frame, then the default detector around each one.
    const double s = options_.decimation;
    cv::resize(image, small_, cv::Size(image.cols / options_.decimation, image.rows / options_.decimation), 0, 0,
               cv::INTER_AREA);
    MarkerObservations coarse;
    detect_in(small_, cv::Rect(0, 0, small_.cols, small_.rows), coarse_, coarse, s);
    out.foreign = coarse.foreign;
    out.duplicates = coarse.duplicates;
    for (const MarkerCorners& c : coarse.markers) {
      double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
      for (const auto& p : c.corners) {
        x0 = std::min(x0, p.x());
        y0 = std::min(y0, p.y());
        x1 = std::max(x1, p.x());
        y1 = std::max(y1, p.y());
      }
      const double m = options_.refine_margin_px + 0.15 * std::max(x1 - x0, y1 - y0);
      const cv::Rect roi = cv::Rect(cv::Point(static_cast<int>(std::floor(x0 - m)), static_cast<int>(std::floor(y0 - m))),
                                    cv::Point(static_cast<int>(std::ceil(x1 + m)), static_cast<int>(std::ceil(y1 + m)))) &
                           full;
      MarkerObservations fine;
      detect_fine(image, roi, fine);
      for (const MarkerCorners& f : fine.markers)
        if (f.marker == c.marker) {
          out.markers.push_back(f);
          break;
        }
    }
  }

  // The default mode, corners refined by cornerSubPix in a window sized for each marker,
  // as OpenCV 4.7 does (relativeCornerRefinmentWinSize): a fixed 11 px window on a 15 px
  // marker reaches across it and pulls corners onto the neighbouring squares of a ChArUco
  // board (OpenCV's screen_charuco.jpg: up to 2.7 px RMS against 0.3 px).
  void detect_fine(const cv::Mat& image, const cv::Rect& roi, MarkerObservations& out) {
    detect_in(image, roi, fine_, out);
    if (!own_subpix_) return;
    const cv::TermCriteria stop(cv::TermCriteria::MAX_ITER | cv::TermCriteria::EPS, options_.subpix_max_iterations,
                                options_.subpix_min_accuracy);
    for (MarkerCorners& m : out.markers) {
      double perimeter = 0.0;
      for (std::size_t k = 0; k < 4; ++k) perimeter += (m.corners[(k + 1) % 4] - m.corners[k]).norm();
      const double module_px = 0.25 * perimeter / cells_[static_cast<std::size_t>(m.marker)];
      const int w = std::clamp(static_cast<int>(kRelativeSubpixWindow * module_px), 1, options_.subpix_window);
      for (std::size_t k = 0; k < 4; ++k)
        points_[k] = cv::Point2f(static_cast<float>(m.corners[k].x() - roi.x), static_cast<float>(m.corners[k].y() - roi.y));
      cv::Mat pts(4, 1, CV_32FC2, points_.data());
      cv::cornerSubPix(grey_, pts, cv::Size(w, w), cv::Size(-1, -1), stop);
      for (std::size_t k = 0; k < 4; ++k) m.corners[k] = {double{points_[k].x} + roi.x, double{points_[k].y} + roi.y};
    }
  }
  // OpenCV 4.7's default: the half window, in marker modules (cells).
  static constexpr double kRelativeSubpixWindow = 0.3;

  [[nodiscard]] std::size_t group_of(int marker) const {
    for (std::size_t g = 0; g < groups_.size(); ++g)
      if (std::find(groups_[g].markers.begin(), groups_[g].markers.end(), marker) != groups_[g].markers.end()) return g;
    return 0;
  }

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
