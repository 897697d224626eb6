#pragma once
// The edge tracker: a tool without markers followed by its edge model, with KLT on its
// surface, as the Fraunhofer architecture's line tracker and ViSP's vpMbEdgeKltTracker do.
//
// Per frame:
//   1. a start pose: the feedback's prediction (a Kalman filter after this stage), else
//      the last pose moved by the last velocity;
//   2. KLT (edges/surface_klt.hpp) carries the start pose to this frame;
//   3. the moving edges (edges/moving_edges.hpp) are searched from there, and the pose is
//      fitted to them (edges/edge_pose.hpp);
//   4. KLT's pose and the edges' pose are fused as a product of Gaussians in the tangent
//      space of SE(3) (fusion/product_of_experts.hpp), when the two agree; when they do
//      not, the edges win and KLT starts over from their pose (its drift corrected).
// The edges must support every pose given out: without an edge fit that passes its checks
// the frame is lost, whatever KLT says.
//
// Initialisation: initialize(T) with a pose the user gives (otrack-track --init-pose), the
// pose of a marker method when the tool also carries markers (edges/edges_with_markers.hpp),
// or poses placed in a learned detector's box (edges/edges_with_detector.hpp). Until the first frame is
// tracked, and after a track is lost, each frame starts from that pose again, with a
// wider search: a lost track re-initialises by the same means (for half a second after a
// loss, the last pose moved on by its velocity is tried first). The frame a (re-)start
// succeeds in is reported lost (`uncertain`); the poses given out begin with the next frame
// that tracks from it. A start from guesses (a detector's) must also survive a second
// opinion on that next frame: the guesses are tried afresh there, and a fresh fit that
// disagrees with the tracked one and fits the edges clearly better replaces it (held back
// in turn); one that disagrees and fits no better leaves the frame lost.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include <otrack/core/camera.hpp>
#include <otrack/core/frame.hpp>
#include <otrack/core/parameters.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/core/prediction.hpp>
#include <otrack/core/se3.hpp>
#include <otrack/core/tool.hpp>
#include <otrack/edges/edge_pose.hpp>
#include <otrack/edges/moving_edges.hpp>
#include <otrack/edges/surface_klt.hpp>
#include <otrack/edges/visible_edges.hpp>
#include <otrack/fusion/product_of_experts.hpp>

namespace otrack {

struct EdgeTrackerOptions {
  VisibleEdgeOptions sample{};
  MovingEdgeOptions search{};
  EdgePoseOptions pose{};
  bool klt = true;
  SurfaceKltOptions klt_options{};
  // KLT's covariance from its point errors leaves out its drift (features slip, a little
  // every frame): scaled by this before it is fused with the edges' pose.
  double klt_covariance_scale = 10.0;
  int init_range_px = 24;          // the search range while (re-)initialising
  double max_disagreement = 25.0;  // Mahalanobis^2 between KLT's pose and the edges': above, KLT starts over
  double max_jump_mm = 40.0;       // a pose this far from the start pose is no track of it
  double start_step_px = 5.0;      // control points' spacing while (re-)starting (start_sample())
  int settle_rounds = 5;           // a (re-)start's fit is searched again from where it ended, until it stays put (settle())
  double recover_s = 0.5;          // after a loss, the last pose moved on (all, half, none of its velocity) is tried this long, then the initial pose alone
  double min_depth_mm = 100.0;     // the working range: the tool origin's depth (implausible outside)
  double max_depth_mm = 2000.0;
};

struct EdgeTrackerStats {
  std::uint64_t frames = 0, tracked = 0, klt_poses = 0, fused = 0, klt_restarts = 0, initialisations = 0;
  std::uint64_t start_replaced = 0, start_refused = 0;  // by a second opinion (see confirm_start())
  int last_points = 0, last_inliers = 0;
  double last_rms_px = 0.0, last_tip_sigma_mm = 0.0;
};

class EdgeTracker {
 public:
  EdgeTracker(const Tool& tool, const CameraModel& camera, EdgeTrackerOptions options = {})
      : tool_(tool), camera_(camera), o_(options), klt_(options.klt_options) {
    if (tool_.model.empty())
      throw std::invalid_argument("otrack::EdgeTracker: tool '" + tool_.name + "' has no edge model (formats.md, \"Edge model\")");
    polarity_.assign(tool_.model.edges.size(), {});
  }

  // The pose to start from, and to start again from after a loss. Throws when no edge of
  // the model shows from it (nothing could confirm a pose there).
  void initialize(const Eigen::Isometry3d& T_camera_tool) {
    sample_visible_edges(tool_.model, camera_, T_camera_tool, o_.sample, points_, visible_);
    if (points_.empty())
      throw std::invalid_argument("otrack::EdgeTracker: no edge of tool '" + tool_.name +
                                  "' is in view from the initial pose (is it in front of the camera, inside the image?)");
    starts_.assign(1, T_camera_tool);
    starts_given_ = true;
    lose();
    lost_pose_.reset();
  }
  // A pose from elsewhere (a marker method) that re-seeds the tracker when it is lost or
  // has gone astray: the next frame starts from it.
  void reinitialize(const ToolPose& pose) {
    if (!pose.tracked()) return;
    starts_.assign(1, pose.T_camera_tool);
    starts_given_ = true;
    lose();
    lost_pose_.reset();
  }
  // Poses to start from, in order, when the tracker is not tracking (a detector's guesses,
  // edges/edges_with_detector.hpp): they replace the initial pose, and each is tried on the
  // next frame after the last pose moved on; the first whose fit passes its checks wins.
  // Unlike reinitialize(), the track (if any) and the memory of the last loss are kept.
  void set_starts(std::span<const Eigen::Isometry3d> starts) {
    starts_.assign(starts.begin(), starts.end());
    starts_given_ = false;  // guesses: a fit from them must come to rest (settle())
  }
  [[nodiscard]] bool initialized() const { return !starts_.empty(); }
  [[nodiscard]] bool tracking() const { return last_.has_value(); }
  // Tracking from a start from guesses that the next frame has yet to confirm: guesses for
  // that frame (set_starts()) give it a second opinion.
  [[nodiscard]] bool confirming() const { return last_ && since_start_ == 1 && !starts_given_; }
  // The last pose tracked (while tracking, or before the last loss), for a prior.
  [[nodiscard]] std::optional<Eigen::Isometry3d> last_known_pose() const { return last_ ? last_ : lost_pose_; }
  [[nodiscard]] const EdgeTrackerStats& stats() const { return stats_; }
  [[nodiscard]] const EdgeModel& model() const { return tool_.model; }
  [[nodiscard]] const CameraModel& camera() const { return camera_; }
  [[nodiscard]] const std::vector<ControlPoint>& control_points() const { return points_; }
  [[nodiscard]] const std::vector<EdgeMatch>& matches() const { return matches_; }
  [[nodiscard]] const std::vector<std::uint8_t>& inliers() const { return inlier_; }
  [[nodiscard]] const EdgeTrackerOptions& options() const { return o_; }
  EdgeTrackerOptions& options() { return o_; }

  // Parameters by name (core/parameters.hpp): edges.range_px, ...
  static constexpr std::string_view stage_name = "edges";
  static constexpr auto parameters() {
    using E = EdgeTracker;
    return std::tuple{
        param<E>("range_px", [](E& e) -> int& { return e.o_.search.range_px; }, {1, 60},
                 "moving edges: pixels searched on each side of the predicted edge"),
        param<E>("init_range_px", [](E& e) -> int& { return e.o_.init_range_px; }, {1, 60},
                 "the same while (re-)initialising"),
        param<E>("step_px", [](E& e) -> double& { return e.o_.sample.step_px; }, {1.0, 100.0},
                 "pixels between control points along an edge"),
        param<E>("min_gradient", [](E& e) -> double& { return e.o_.search.min_gradient; }, {0.0, 255.0},
                 "grey levels per pixel: a weaker step is no edge"),
        param<E>("min_inlier_share", [](E& e) -> double& { return e.o_.pose.min_inlier_share; }, {0.0, 1.0},
                 "share of the control points that must agree with the pose"),
        param<E>("max_rms_px", [](E& e) -> double& { return e.o_.pose.max_rms_px; }, {0.05, 20.0},
                 "RMS distance of the agreeing points to the model edges (pixels)"),
        param<E>("max_tip_sigma_mm", [](E& e) -> double& { return e.o_.pose.max_tip_sigma_mm; }, {0.01, 100.0},
                 "the tip's standard deviation the edges must pin it to (mm)"),
        param<E>("klt", [](E& e) -> bool& { return e.o_.klt; }, {0, 1}, "KLT on the model's surface, fused with the edges")};
  }

  ToolPose process(const Frame<Bgr8>& frame) { return track(frame, std::nullopt); }

  template <Predictor P>
  ToolPose process(const Frame<Bgr8>& frame, const P& predictor) {
    return track(frame, last_ ? predictor.predict(frame.stamp.timestamp) : std::nullopt);
  }

 private:
  void lose() {
    if (last_) {
      lost_pose_ = last_;
      lost_velocity_ = velocity_;
      lost_time_ = last_time_;
    }
    last_.reset();
    velocity_.setZero();
    klt_.reset();
    polarity_.assign(tool_.model.edges.size(), {});
  }

  ToolPose track(const Frame<Bgr8>& frame, const std::optional<PosePrediction>& prediction) {
    ++stats_.frames;
    if (!measurable(frame, camera_.width(), camera_.height())) return ToolPose::lost(frame.stamp, LostReason::bad_frame);
    if (starts_.empty() && !last_) return ToolPose::lost(frame.stamp, LostReason::no_markers);
    const cv::Mat image = frame.image.mat();
    bool cold = !last_;
    const double t = frame.stamp.timestamp;
    MovingEdgeOptions search = o_.search;
    // Wide while (re-)initialising and on the frame after: a start pose is coarse.
    if (cold || since_start_ < 2) search.range_px = std::max(search.range_px, o_.init_range_px);
    Eigen::Isometry3d start;
    std::optional<KltFit> klt;
    EdgeFit fit;
    if (cold) {
      // (Re-)initialising: the last pose moved on for a short while after a loss, then the
      // start poses (the user's, a marker method's, a detector's).
      ++stats_.initialisations;
      fit = start_fit(image, search, t, start);
    } else {
      start = prediction ? prediction->T_camera_tool : apply_increment(velocity_ * (t - last_time_), *last_);
      // KLT first: it brings the start pose to this frame.
      if (o_.klt) klt = klt_.track(image, camera_, start);
      if (klt) ++stats_.klt_poses;
      fit = fit_edges(image, klt ? klt->T_camera_tool : start, search);
      if (!fit.ok() && klt) {  // KLT may have led it astray: the plain start pose once more
        const EdgeFit again = fit_edges(image, start, search);
        if (again.ok()) {
          fit = again;
          klt.reset();
          klt_.reset();
          ++stats_.klt_restarts;
        }
      }
      if (!fit.ok() && search.range_px < o_.init_range_px) {  // a fast move: once more, searching wider
        MovingEdgeOptions wide = search;
        wide.range_px = o_.init_range_px;
        const EdgeFit again = fit_edges(image, klt ? klt->T_camera_tool : start, wide);
        if (again.ok()) fit = again;
      }
    }
    stats_.last_points = fit.points;
    stats_.last_inliers = fit.inliers;
    stats_.last_rms_px = fit.rms_px;
    stats_.last_tip_sigma_mm = fit.tip_sigma_mm;
    if (!fit.ok() || !plausible(fit.T_camera_tool) ||
        (!cold && (fit.T_camera_tool.translation() - start.translation()).norm() > o_.max_jump_mm)) {
      lose();
      return ToolPose::lost(frame.stamp, fit.ok() ? LostReason::implausible_pose : fit.why, fit.inliers);
    }
    if (!cold && confirming()) {
      switch (confirm_start(image, search, t, fit)) {
        case Opinion::agrees: break;
        case Opinion::replaces:  // the fresh fit is a start of its own, held back as one
          lose();
          lost_pose_.reset();
          klt.reset();
          cold = true;
          break;
        case Opinion::refuses:
          lose();
          lost_pose_.reset();
          return ToolPose::lost(frame.stamp, LostReason::uncertain, fit.inliers);
      }
    }
    ToolPose pose = ToolPose::tracked_pose(frame.stamp, fit.T_camera_tool, tool_.tip, fit.inliers, fit.rms_px, fit.covariance);
    if (klt && !cold) {
      ToolPose klt_pose = ToolPose::tracked_pose(frame.stamp, klt->T_camera_tool, tool_.tip, klt->inliers, klt->rms_px,
                                                 klt->covariance * o_.klt_covariance_scale);
      if (pose_mahalanobis2(klt_pose, pose) <= o_.max_disagreement) {
        const std::array<ToolPose, 2> experts{pose, klt_pose};
        // The fused pose must still be one the edges support: their agreeing points within
        // max_rms_px of it, and inside the working range; else the edges' own pose stands.
        if (const auto fused = fuse_poses(experts); fused && plausible(fused->T_camera_tool)) {
          const double rms = inlier_rms(fused->T_camera_tool);
          if (rms <= o_.pose.max_rms_px) {
            pose = *fused;
            pose.markers_used = fit.inliers;
            pose.rms_reprojection_px = rms;
            ++stats_.fused;
          }
        }
      } else {
        klt_.reset();  // drifted: start over from the edges' pose
        ++stats_.klt_restarts;
      }
    }
    update_polarity(points_, matches_, inlier_, tool_.model.edges.size(), polarity_, votes_, searched_);
    if (o_.klt) klt_.refresh(image, camera_, tool_.model, pose.T_camera_tool);
    // The velocity for the next start pose (when no feedback gives one).
    if (last_ && frame.stamp.timestamp > last_time_) {
      PoseIncrement d;
      d.head<3>() = pose.T_camera_tool.translation() - last_->translation();
      d.tail<3>() = so3_log(pose.T_camera_tool.linear() * last_->linear().transpose());
      velocity_ = d / (frame.stamp.timestamp - last_time_);
    } else {
      velocity_.setZero();
    }
    last_ = pose.T_camera_tool;
    last_time_ = frame.stamp.timestamp;
    // A (re-)initialised pose is held back until the next frame tracks from it: a start
    // from a pose far off can settle on a wrong fit that passes the checks once, but not
    // twice in a row.
    since_start_ = cold ? 1 : since_start_ + 1;
    if (cold) return ToolPose::lost(frame.stamp, LostReason::uncertain, fit.inliers);
    ++stats_.tracked;
    return pose;
  }

  // The fits a cold frame tries, in order: from the last pose moved on, for a short while
  // after a loss, then from the start poses (the user's, a marker method's, a detector's),
  // each settled (settle()) once it passes its checks. `take(fit, start)` says whether to
  // stop; the last fit tried is returned.
  template <class Take>
  EdgeFit try_starts(const cv::Mat& image, const MovingEdgeOptions& search, double t, Take&& take) {
    tries_.clear();
    if (lost_pose_ && t >= lost_time_ && t - lost_time_ <= o_.recover_s)
      for (const double share : {1.0, 0.5, 0.0})  // the motion may have slowed since
        tries_.push_back(apply_increment(lost_velocity_ * (share * (t - lost_time_)), *lost_pose_));
    const std::size_t guesses = tries_.size();
    tries_.insert(tries_.end(), starts_.begin(), starts_.end());
    EdgeFit fit;
    fit.why = LostReason::no_markers;
    for (std::size_t k = 0; k < tries_.size(); ++k) {
      fit = fit_edges(image, tries_[k], search, start_sample());
      if (fit.ok() && plausible(fit.T_camera_tool)) fit = settle(image, fit, starts_given_ && k >= guesses);
      if (take(fit, tries_[k])) break;
    }
    return fit;
  }
  // A cold frame's fit: the first that passes its checks and comes to rest. `start` is the
  // pose it began from.
  EdgeFit start_fit(const cv::Mat& image, const MovingEdgeOptions& search, double t, Eigen::Isometry3d& start) {
    return try_starts(image, search, t, [&](const EdgeFit& fit, const Eigen::Isometry3d& from) {
      start = from;
      return fit.ok() && plausible(fit.T_camera_tool);
    });
  }

  // The second opinion on a start from guesses, on the frame that tracks from it: every
  // guess is fitted afresh, and a fit that passes its checks, comes to rest and lands
  // elsewhere (the tip or the origin over 5 sigma of the two fits from both the tracked pose
  // and its refit) is a rival. Holding back alone did not refuse a start 48 mm too far and turned 19 degrees
  // (an ambiguity of depth against turn, docs/results.md "Started by the learned
  // detector"): it fitted at 1.0 px and was tracked for 30 frames as it crept to the truth,
  // while a fresh start on the next frame fitted at 0.3 px. The better of the tracked pose
  // and its best rival wins if clearly better (RMS under 0.7 of the other's, both sampled
  // as starts are); if neither is, the frame gives no pose.
  enum class Opinion { agrees, replaces, refuses };
  Opinion confirm_start(const cv::Mat& image, const MovingEdgeOptions& search, double t, EdgeFit& tracked) {
    const std::vector<ControlPoint> points = points_;  // the tracked fit's, for what follows it
    const std::vector<EdgeMatch> matches = matches_;
    const std::vector<std::uint8_t> inliers = inlier_;
    // As a cold frame fits, without the edges' polarities learned from the start: those
    // would favour it.
    EdgePolarity learned = std::exchange(polarity_, EdgePolarity(tool_.model.edges.size()));
    // The tracked pose refitted as a start is; should that fail its checks, the tracked fit
    // itself stands in (a weak start is no reason to skip the check).
    const EdgeFit refit = fit_edges(image, tracked.T_camera_tool, search, start_sample());
    const EdgeFit mine = refit.ok() ? refit : tracked;
    const auto apart_mm = [&](const EdgeFit& a, const EdgeFit& b) {
      return std::max((a.T_camera_tool.translation() - b.T_camera_tool.translation()).norm(),
                      (a.T_camera_tool * tool_.tip - b.T_camera_tool * tool_.tip).norm());
    };
    std::optional<EdgeFit> rival;
    try_starts(image, search, t, [&](const EdgeFit& fit, const Eigen::Isometry3d&) {
      if (!fit.ok() || !plausible(fit.T_camera_tool)) return false;
      const double apart = std::min(apart_mm(fit, tracked), apart_mm(fit, mine));  // far from both
      if (apart > 5.0 * std::hypot(fit.tip_sigma_mm, mine.tip_sigma_mm) && (!rival || fit.rms_px < rival->rms_px))
        rival = fit;
      return false;
    });
    if (rival && rival->rms_px < 0.7 * mine.rms_px) {
      // The rival is the start now: fitted again, so that the points are its own.
      const EdgeFit again = fit_edges(image, rival->T_camera_tool, search, start_sample());
      if (again.ok() && plausible(again.T_camera_tool)) {
        tracked = again;
        ++stats_.start_replaced;
        return Opinion::replaces;
      }
    } else if (!rival || mine.rms_px < 0.7 * rival->rms_px) {
      points_ = points;
      matches_ = matches;
      inlier_ = inliers;
      polarity_ = std::move(learned);
      return Opinion::agrees;
    }
    ++stats_.start_refused;
    return Opinion::refuses;
  }

  // A fit from a start far off is made with the edges seen from there: searched again from
  // where it ended (the edges seen from there, the usual range) until it stays put, by the
  // moves of the tool's origin and tip from round to round. A guessed start (a detector's,
  // the last pose moved on) must come to rest: a move under 0.2 mm. A given one (the
  // user's, a marker method's) may also swing about its place: a move within twice the
  // tip's standard deviation that goes back against the one before (each search samples
  // other points: 0.5 mm back and forth on the instrument with points 7 px apart). Rest
  // alone let no wrong guess through in docs/results.md's trials, where the swing let one
  // settle 5 mm off. A start that fails its checks on the way was wrong.
  EdgeFit settle(const cv::Mat& image, EdgeFit fit, bool given) {
    Eigen::Matrix<double, 6, 1> last_move = Eigen::Matrix<double, 6, 1>::Zero();
    for (int round = 0; round < o_.settle_rounds; ++round) {
      const EdgeFit again = fit_edges(image, fit.T_camera_tool, o_.search, start_sample());
      if (!again.ok() || !plausible(again.T_camera_tool)) return again;
      Eigen::Matrix<double, 6, 1> move;
      move.head<3>() = again.T_camera_tool.translation() - fit.T_camera_tool.translation();
      move.tail<3>() = again.T_camera_tool * tool_.tip - fit.T_camera_tool * tool_.tip;
      const double moved_mm = std::max(move.head<3>().norm(), move.tail<3>().norm());
      const bool swings_back = given && round > 0 && move.dot(last_move) < 0.0 && moved_mm < 2.0 * again.tip_sigma_mm;
      fit = again;
      if (moved_mm < 0.2 || swings_back) return fit;
      last_move = move;
    }
    fit.why = LostReason::uncertain;  // still moving: not settled on anything
    return fit;
  }

  // RMS distance of the last fit's agreeing points to the model edges at T.
  [[nodiscard]] double inlier_rms(const Eigen::Isometry3d& T) const {
    double ss = 0.0;
    int n = 0;
    for (std::size_t i = 0; i < points_.size(); ++i) {
      if (!inlier_[i]) continue;
      double r = 0.0;
      if (!detail::edge_residual(camera_, T, points_[i], points_[i].pixel + matches_[i].offset * points_[i].normal, r))
        return std::numeric_limits<double>::infinity();
      ss += r * r;
      ++n;
    }
    return n > 0 ? std::sqrt(ss / n) : std::numeric_limits<double>::infinity();
  }

  [[nodiscard]] bool plausible(const Eigen::Isometry3d& T) const {
    const double z = T.translation().z();
    return z >= o_.min_depth_mm && z <= o_.max_depth_mm;
  }

  // (Re-)starts sample the edges more densely than tracking does: points 8 px apart let
  // wrong starts settle 5 to 30 mm off in docs/results.md's trials, 5 px apart none.
  [[nodiscard]] VisibleEdgeOptions start_sample() const {
    VisibleEdgeOptions s = o_.sample;
    s.step_px = std::min(s.step_px, o_.start_step_px);
    return s;
  }

  EdgeFit fit_edges(const cv::Mat& image, const Eigen::Isometry3d& T, const MovingEdgeOptions& search) {
    return fit_edges(image, T, search, o_.sample);
  }
  EdgeFit fit_edges(const cv::Mat& image, const Eigen::Isometry3d& T, const MovingEdgeOptions& search,
                    const VisibleEdgeOptions& sample) {
    sample_visible_edges(tool_.model, camera_, T, sample, points_, visible_);
    if (points_.empty()) {
      EdgeFit none;
      none.why = LostReason::no_markers;
      return none;
    }
    // Only the pixels the search can reach are made grey.
    double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
    for (const ControlPoint& cp : points_) {
      x0 = std::min(x0, cp.pixel.x());
      y0 = std::min(y0, cp.pixel.y());
      x1 = std::max(x1, cp.pixel.x());
      y1 = std::max(y1, cp.pixel.y());
    }
    const double m = search.range_px + search.tangent_taps + 4;
    const cv::Rect r = cv::Rect(cv::Point(static_cast<int>(x0 - m), static_cast<int>(y0 - m)),
                                cv::Point(static_cast<int>(x1 + m) + 1, static_cast<int>(y1 + m) + 1)) &
                       cv::Rect(0, 0, image.cols, image.rows);
    if (r.area() == 0) {
      EdgeFit none;
      none.why = LostReason::no_markers;
      return none;
    }
    // KLT's crop of this frame holds it as a rule: read from there rather than convert again
    // (a view of KLT's buffer, never written; gray_ stays our own).
    cv::Mat grey;
    if (const auto view = klt_.grey_of(r)) {
      grey = *view;
    } else {
      cv::cvtColor(image(r), gray_, cv::COLOR_BGR2GRAY);
      grey = gray_;
    }
    search_moving_edges(grey, Eigen::Vector2d(r.x, r.y), points_, polarity_, search, matches_);
    return fit_edge_pose(camera_, T, points_, matches_, tool_.tip, o_.pose, inlier_, fit_scratch_);
  }

  Tool tool_;
  CameraModel camera_;
  EdgeTrackerOptions o_;
  SurfaceKlt klt_;
  std::optional<Eigen::Isometry3d> last_, lost_pose_;
  bool starts_given_ = false;  // starts_ from initialize()/reinitialize(), not guesses
  std::vector<Eigen::Isometry3d> starts_, tries_;  // the poses a cold start tries (the last pose moved on, then starts_)
  double last_time_ = 0.0, lost_time_ = 0.0;
  int since_start_ = 0;  // frames tracked since the last (re-)initialisation
  PoseIncrement lost_velocity_ = PoseIncrement::Zero();
  PoseIncrement velocity_ = PoseIncrement::Zero();  // per second, in the pose tangent
  EdgePolarity polarity_;
  std::vector<ControlPoint> points_;
  std::vector<EdgeMatch> matches_;
  std::vector<std::uint8_t> inlier_;
  VisibleEdgeScratch visible_;
  EdgeFitScratch fit_scratch_;
  std::vector<std::array<int, kEdgeBins>> votes_, searched_;
  cv::Mat gray_;
  EdgeTrackerStats stats_;
};

}  // namespace otrack
