#pragma once
// The tuning window (the Fraunhofer GUI's attribute editor): the live frame with the tool's
// pose drawn on it, and a trackbar for each parameter of the pipeline (OpenCV highgui). A
// moved trackbar posts its value to the pipeline (Pipeline::post_parameter), which applies
// it before the next frame; a value the stage refuses is shown in the status line.
//
//   auto tracker = otrack::sphere_tracker(otrack::VideoSource{"session.mp4"}, camera, tool)
//                | otrack::TuningWindow{camera};
//   tracker.stage<otrack::TuningWindow>().attach(tracker, [&]() -> const cv::Mat& {
//     return tracker.stage<0>().last_image(); });                  // the frame the pose is of
//   tracker.run();
//
// A sink at the end of the pipeline (it consumes the ToolPose). Without a display (no
// DISPLAY or WAYLAND_DISPLAY) it opens nothing and says so once: highgui would abort.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/highgui.hpp>
#include <opencv2/imgproc.hpp>

#include <otrack/core/camera.hpp>
#include <otrack/core/parameters.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/viz/display.hpp>
#include <otrack/viz/overlay_draw.hpp>

namespace otrack {

// A trackbar's positions 0..steps mapped onto a parameter's values: every value of a narrow
// integer range, else `steps` steps over the declared range where it is finite and narrow
// enough to be useful, or around the starting value (a quarter to four times it).
struct TrackbarScale {
  double lo = 0.0, hi = 1.0;
  int steps = 1;
  bool integer = false;

  static TrackbarScale for_parameter(const ParameterRef& p, double start, int steps = 1000) {
    TrackbarScale s;
    s.integer = p.type != "double";
    double lo = p.range.min, hi = p.range.max;
    const bool wide = !std::isfinite(lo) || !std::isfinite(hi) || (hi - lo) > 1000.0 * std::max(1.0, std::abs(start));
    if (wide) {
      lo = std::max(lo, start > 0.0 ? start / 4.0 : start * 4.0);
      hi = std::min(hi, start > 0.0 ? start * 4.0 : (start < 0.0 ? start / 4.0 : lo + 1.0));
      if (!(hi > lo)) hi = lo + 1.0;
    }
    s.lo = lo;
    s.hi = hi;
    s.steps = s.integer && hi - lo <= steps ? std::max(1, static_cast<int>(hi - lo)) : steps;
    return s;
  }
  [[nodiscard]] int position(double v) const {
    return std::clamp(static_cast<int>(std::lround((v - lo) / (hi - lo) * steps)), 0, steps);
  }
  [[nodiscard]] double value(int position) const {
    const double v = lo + (hi - lo) * position / steps;
    return integer ? std::round(v) : v;
  }
};

struct TuningWindowOptions {
  std::string window = "otrack: tune";
  int max_width = 1280;  // the frame is shown shrunk to this width at most
};

class TuningWindow {
 public:
  explicit TuningWindow(const CameraModel& camera, TuningWindowOptions options = {})
      : camera_(camera), cv_camera_(camera), options_(std::move(options)) {}
  TuningWindow(const TuningWindow&) = delete;  // the trackbars point at its sliders
  TuningWindow& operator=(const TuningWindow&) = delete;
  TuningWindow(TuningWindow&&) = default;
  TuningWindow& operator=(TuningWindow&&) = default;

  // Once the pipeline is built and will not move: its parameters become trackbars, a moved
  // one is posted to it, and `frame` gives the image the current pose is of.
  template <class P>
  void attach(P& pipeline, std::function<const cv::Mat&()> frame) {
    frame_ = std::move(frame);
    post_ = [&pipeline](const std::string& name, const std::string& value) { pipeline.post_parameter(name, value); };
    refused_ = [&pipeline] { return pipeline.refused_parameters(); };
    table_ = [&pipeline] { return pipeline.parameters(); };
    sliders_.clear();
    for (const ParameterRef& p : pipeline.parameters()) {
      const double start = p.get();
      sliders_.push_back({p.name, p.type, TrackbarScale::for_parameter(p, start), 0, this});
      sliders_.back().position = sliders_.back().scale.position(start);
    }
  }

  // The pipeline's output: a ToolPose is drawn; anything else just shows the frame.
  template <class T>
  void consume(const T& out) {
    if constexpr (std::is_same_v<T, ToolPose>) show(out);
    else show(ToolPose::lost(Stamp{}, LostReason::no_markers));
  }

  void show(const ToolPose& pose) {
    if (!open()) return;
    const std::vector<std::string> refused = refused_ ? refused_() : std::vector<std::string>{};
    for (const std::string& why : refused) message_ = "refused: " + why;
    if (!refused.empty()) resync();  // a refused value's trackbar goes back to the value kept
    const cv::Mat& image = frame_ ? frame_() : empty_;
    if (image.empty()) {
      canvas_.create(360, 640, CV_8UC3);
      canvas_.setTo(cv::Scalar(40, 40, 40));
    } else {
      image.copyTo(canvas_);
      draw_tool_pose(canvas_, pose, camera_, cv_camera_);
    }
    const double latency_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - pose.stamp.arrival).count();
    draw_status(canvas_, pose, pose.stamp.arrival.time_since_epoch().count() != 0 ? latency_ms : 0.0, "tune");
    if (!message_.empty())
      cv::putText(canvas_, message_, {10, canvas_.rows - 16}, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(80, 200, 255), 2,
                  cv::LINE_AA);
    if (canvas_.cols > options_.max_width) {
      const double f = static_cast<double>(options_.max_width) / canvas_.cols;
      cv::resize(canvas_, shown_, {}, f, f, cv::INTER_AREA);
    } else {
      shown_ = canvas_;
    }
    cv::imshow(options_.window, shown_);
    cv::waitKey(1);
  }

  void finalize() {
    if (created_) cv::destroyWindow(options_.window);
    created_ = false;
  }

  // The trackbars' names, in the order of the pipeline's parameters (for tests).
  [[nodiscard]] std::vector<std::string> trackbars() const {
    std::vector<std::string> out;
    for (const Slider& s : sliders_) out.push_back(s.name);
    return out;
  }
  // What dragging trackbar `index` to `position` does (highgui calls it; so may a test):
  // the value is posted to the pipeline, and what happened shown in the window.
  void move_trackbar(std::size_t index, int position) {
    Slider& s = sliders_.at(index);
    if (position == s.position) return;
    s.position = position;
    const std::string value = detail::format_parameter(s.type, s.scale.value(position));
    try {
      post_(s.name, value);
      message_ = s.name + " = " + value;
    } catch (const ParameterError& e) {
      message_ = e.what();
    }
  }
  [[nodiscard]] const std::string& message() const { return message_; }

  // Every trackbar to its parameter's current value (after a refusal: the value the stage
  // kept). The window does this itself when a change is refused.
  void resync() {
    if (!table_) return;
    const std::vector<ParameterRef> table = table_();
    for (std::size_t i = 0; i < sliders_.size() && i < table.size(); ++i) {
      Slider& s = sliders_[i];
      const int position = s.scale.position(table[i].get());
      if (position == s.position) continue;
      s.position = position;  // first: setTrackbarPos calls back, and an equal position posts nothing
      if (created_) cv::setTrackbarPos(s.name, options_.window, position);
    }
  }
  // Where trackbar `index` stands (for tests).
  [[nodiscard]] int position(std::size_t index) const { return sliders_.at(index).position; }

  // What a trackbar at `position` posts for parameter `index` (for tests).
  [[nodiscard]] std::string value_at(std::size_t index, int position) const {
    return detail::format_parameter(sliders_.at(index).type, sliders_.at(index).scale.value(position));
  }

 private:
  struct Slider {
    std::string name;
    std::string_view type;
    TrackbarScale scale;
    int position = 0;
    TuningWindow* owner = nullptr;
  };

  bool open() {
    if (created_) return true;
    if (!has_display()) {
      if (!warned_) std::fprintf(stderr, "otrack::TuningWindow: no display (DISPLAY is not set): no window\n");
      warned_ = true;
      return false;
    }
    cv::namedWindow(options_.window, cv::WINDOW_AUTOSIZE);
    for (Slider& s : sliders_) {
      s.owner = this;
      cv::createTrackbar(s.name, options_.window, nullptr, s.scale.steps, &TuningWindow::moved, &s);
      cv::setTrackbarPos(s.name, options_.window, s.position);
    }
    created_ = true;
    return true;
  }

  static void moved(int position, void* user) {
    auto* s = static_cast<Slider*>(user);
    s->owner->move_trackbar(static_cast<std::size_t>(s - s->owner->sliders_.data()), position);
  }

  CameraModel camera_;
  CvCamera cv_camera_;
  TuningWindowOptions options_;
  std::function<const cv::Mat&()> frame_;
  std::function<void(const std::string&, const std::string&)> post_;
  std::function<std::vector<std::string>()> refused_;
  std::function<std::vector<ParameterRef>()> table_;
  std::vector<Slider> sliders_;
  std::string message_;
  cv::Mat canvas_, shown_, empty_;
  bool created_ = false, warned_ = false;
};

}  // namespace otrack
