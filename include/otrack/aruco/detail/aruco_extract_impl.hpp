#pragma once
// The definitions behind otrack/aruco/aruco_extract.hpp: inline in the header-only library,
// compiled once into otrack::compiled otherwise (core/config.hpp).

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>
#include <otrack/aruco/aruco_extract.hpp>

namespace otrack {

OTRACK_INLINE ArucoExtract::ArucoExtract(const Tool& tool, const CameraModel& camera,
                                         ArucoExtractOptions options)
    : camera_(camera), options_(options) {
  if (tool.kind != MarkerKind::aruco || tool.aruco.empty())
    throw std::invalid_argument("otrack::ArucoExtract: tool '" + tool.name + "' carries no ArUco marker");
  if (tool.aruco.size() > kMaxToolMarkers)
    throw std::invalid_argument("otrack::ArucoExtract: tool '" + tool.name + "' has more than " +
                                std::to_string(kMaxToolMarkers) + " markers");
  for (std::size_t i = 0; i < tool.aruco.size(); ++i) {
    const ArucoMarker& m = tool.aruco[i];
    const int dict = aruco_dictionary_id(m.dictionary);
    auto g =
        std::find_if(groups_.begin(), groups_.end(), [&](const Group& x) { return x.dictionary_id == dict; });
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
    in_window_->adaptiveThreshWinSizeMin = in_window_->adaptiveThreshWinSizeMax =
        options_.window_threshold_px;
  shrunk_window_ = options_.window_aruco3 && (options_.refinement == CornerRefinement::subpix ||
                                              options_.refinement == CornerRefinement::edges);
  in_shrunk_window_ = make_parameters(true);
  in_shrunk_window_->adaptiveThreshWinSizeMin = in_window_->adaptiveThreshWinSizeMin;
  in_shrunk_window_->adaptiveThreshWinSizeMax = in_window_->adaptiveThreshWinSizeMax;
  in_shrunk_window_->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE;
  coarse_ = make_parameters(options_.full_frame == FullFrame::aruco3 ||
                            options_.full_frame == FullFrame::aruco3_then_standard);
  tool_markers_ = tool.aruco.size();
  if (options_.full_frame == FullFrame::decimated)
    coarse_->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE;
}

OTRACK_INLINE bool ArucoExtract::subpix_in(const cv::Rect& roi, MarkerObservations& out) {
  if (out.markers.empty()) return true;
  const double copy_px = 1.0 + (std::max(roi.width, roi.height) *
                                static_cast<double>(in_shrunk_window_->minMarkerLengthRatioOriginalImg)) /
                                   in_shrunk_window_->minSideLengthCanonicalImg;  // OpenCV's shrink, inverted
  const double limit = 1.0 + copy_px;
  const cv::TermCriteria stop(cv::TermCriteria::MAX_ITER | cv::TermCriteria::EPS,
                              options_.subpix_max_iterations, options_.subpix_min_accuracy);
  for (MarkerCorners& m : out.markers) {
    for (std::size_t k = 0; k < 4; ++k)
      points_[k] = cv::Point2f(static_cast<float>(m.corners[k].x() - roi.x),
                               static_cast<float>(m.corners[k].y() - roi.y));
    cv::Mat pts(4, 1, CV_32FC2, points_.data());
    cv::cornerSubPix(grey_, pts, cv::Size(options_.subpix_window, options_.subpix_window), cv::Size(-1, -1),
                     stop);
    for (std::size_t k = 0; k < 4; ++k) {
      const Eigen::Vector2d c{double{points_[k].x} + roi.x, double{points_[k].y} + roi.y};
      if ((c - m.corners[k]).norm() > limit) return false;
      m.corners[k] = c;
    }
  }
  return true;
}

OTRACK_INLINE void ArucoExtract::refine_edges(const cv::Mat& image, MarkerObservations& out) const {
  if (options_.refinement != CornerRefinement::edges) return;
  for (MarkerCorners& m : out.markers)
    refine_corners_on_edges(image, camera_, cells_[static_cast<std::size_t>(m.marker)], m.corners,
                            options_.edges);
}

OTRACK_INLINE cv::Ptr<cv::aruco::DetectorParameters> ArucoExtract::make_parameters(bool aruco3) const {
  auto p = cv::aruco::DetectorParameters::create();
  switch (options_.refinement) {
    case CornerRefinement::none:
      p->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE;
      break;
    case CornerRefinement::edges:
    case CornerRefinement::subpix:
      p->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
      break;
    case CornerRefinement::contour:
      p->cornerRefinementMethod = cv::aruco::CORNER_REFINE_CONTOUR;
      break;
  }
  p->cornerRefinementMinAccuracy = options_.subpix_min_accuracy;
  p->cornerRefinementMaxIterations = options_.subpix_max_iterations;
  p->cornerRefinementWinSize = options_.subpix_window;
  p->useAruco3Detection = aruco3;
  if (aruco3) p->minMarkerLengthRatioOriginalImg = options_.aruco3_min_marker_share;
  return p;
}

OTRACK_INLINE void ArucoExtract::collect(const Group& g, const cv::Rect& roi, double scale,
                                         MarkerObservations& out) {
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

OTRACK_INLINE void ArucoExtract::detect_full(const cv::Mat& image, MarkerObservations& out) {
  const cv::Rect full(0, 0, image.cols, image.rows);
  if (image.cols < kMinSearchSide || image.rows < kMinSearchSide) return;  // (and the decimated copy would be empty)
  switch (options_.full_frame) {
    case FullFrame::standard:
      detect_fine(image, full, out);
      return;
    case FullFrame::aruco3:
      detect_in(image, full, coarse_, out);
      return;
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
  cv::resize(image, small_, cv::Size(image.cols / options_.decimation, image.rows / options_.decimation), 0,
             0, cv::INTER_AREA);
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
    const cv::Rect roi =
        cv::Rect(cv::Point(static_cast<int>(std::floor(x0 - m)), static_cast<int>(std::floor(y0 - m))),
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

OTRACK_INLINE void ArucoExtract::detect_fine(const cv::Mat& image, const cv::Rect& roi,
                                             MarkerObservations& out) {
  detect_in(image, roi, fine_, out);
  if (!own_subpix_) return;
  const cv::TermCriteria stop(cv::TermCriteria::MAX_ITER | cv::TermCriteria::EPS,
                              options_.subpix_max_iterations, options_.subpix_min_accuracy);
  for (MarkerCorners& m : out.markers) {
    double perimeter = 0.0;
    for (std::size_t k = 0; k < 4; ++k) perimeter += (m.corners[(k + 1) % 4] - m.corners[k]).norm();
    const double module_px = 0.25 * perimeter / cells_[static_cast<std::size_t>(m.marker)];
    const int w = std::clamp(static_cast<int>(kRelativeSubpixWindow * module_px), 1, options_.subpix_window);
    for (std::size_t k = 0; k < 4; ++k)
      points_[k] = cv::Point2f(static_cast<float>(m.corners[k].x() - roi.x),
                               static_cast<float>(m.corners[k].y() - roi.y));
    cv::Mat pts(4, 1, CV_32FC2, points_.data());
    cv::cornerSubPix(grey_, pts, cv::Size(w, w), cv::Size(-1, -1), stop);
    for (std::size_t k = 0; k < 4; ++k)
      m.corners[k] = {double{points_[k].x} + roi.x, double{points_[k].y} + roi.y};
  }
}

OTRACK_INLINE std::size_t ArucoExtract::group_of(int marker) const {
  for (std::size_t g = 0; g < groups_.size(); ++g)
    if (std::find(groups_[g].markers.begin(), groups_[g].markers.end(), marker) != groups_[g].markers.end())
      return g;
  return 0;
}

}  // namespace otrack
