#pragma once
// A box tracker from a compile-time pack of experts (tracking/box_experts.hpp), fused as
// Product of Tracking Experts has it:
//
// - a track starts from a detection whose score passes min_score (PoTE bootstraps from
//   high-confidence detections), or from a box the user gives (start());
// - each frame, the followers (KLT, flow) carry the last box forward and the detectors look
//   for the tool; a detection takes part only if its score passes min_score and it overlaps
//   the last box (PoTE eq. 5; of several, the best scored);
// - every box that took part is a Gaussian over the box centre and the centre is their
//   product (eq. 3); the box keeps the size of the last detection (PoTE's choice). The
//   Gaussians' covariances (BoxUncertainty):
//     learned (the default): a detector's own; a follower's own plus what its errors
//       against the detections have been (a running mean of their outer products,
//       starting from PoTE's eq. 4). A follower's own spread does not show its
//       systematic errors (DIS underestimates large motions, KLT lags in blur); its record
//       against the detections does, and an expert that has been wrong weighs less;
//     expert: each expert's own;
//     box_size: PoTE's eq. 4 for every expert, from the box's size;
// - a follower farther from the detection than both their covariances allow (a squared
//   Mahalanobis distance above max_disagreement, 99 % in 2-D) sits the frame out of the
//   product: the product of Gaussians assumes its experts see the same thing. Without a
//   detection the most certain follower (its record included) is the reference instead:
//   followers that part ways are not averaged into a box neither saw (split_followers);
// - on a detection, a follower is re-seeded on the fused box (which, a disagreeing
//   follower having sat out, is the detection's place) when it disagrees with the
//   detection (IoU below reseed_iou), drifts (it lost most of what it followed) or did
//   not answer, as the Fraunhofer KLT was re-initialised by its absolute tracker;
// - a track that no detection has confirmed for regate_frames frames takes a detection
//   that does not overlap it (it restarts there): the followers have carried it that long
//   on their own and may have drifted off the tool, and a detection scoring above
//   min_score outranks them (PoTE's overlap test assumes the last box is right);
// - with no expert answering, or no detection for max_frames_undetected frames, the track
//   is lost: no box is reported until a detection starts a new one.
//
// BoxFusion::detector_first is the usual baseline instead of the product: the detection
// when there is one, else the first follower's box.
//
//   otrack::BoxTracker tracker{otrack::BoxTrackerOptions{}, detector, otrack::KltBox{}, otrack::FlowBox{}};
//   auto pipeline = source | std::move(tracker) | otrack::BoxMetrics{truths};

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <tuple>
#include <type_traits>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <otrack/core/box.hpp>
#include <otrack/core/frame.hpp>
#include <otrack/core/static_vector.hpp>
#include <otrack/fusion/product_of_experts.hpp>
#include <otrack/tracking/box_experts.hpp>

namespace otrack {

enum class BoxFusion { product, detector_first };
enum class BoxUncertainty { learned, expert, box_size };

struct BoxTrackerOptions {
  BoxFusion fusion = BoxFusion::product;
  BoxUncertainty uncertainty = BoxUncertainty::learned;
  double error_memory = 0.2;       // learned: the weight of the newest error in a follower's record
  double max_disagreement = 9.21;  // squared Mahalanobis distance from the reference (the detection) beyond which a follower sits out
  double min_score = 0.5;          // PoTE's tau_thresh
  double reseed_iou = 0.5;         // a follower overlapping the detection less is re-seeded
  int max_frames_undetected = 30;  // a track no detection confirmed for this long is lost (0: no limit)
  int regate_frames = 5;           // ... for this long, it takes a detection that does not overlap it
  bool split_followers = true;     // product, no detection: followers that disagree with the most certain one sit out
};

// What the tracker says of one frame.
struct TrackedBox {
  Stamp stamp;
  std::optional<Box> box;            // empty: lost
  std::optional<Gaussian2> centre;   // the fused centre and its covariance, when tracked
  std::uint32_t answered = 0;        // bit k: expert k of the pack took part
  bool detected = false;             // a detection took part
  [[nodiscard]] bool tracked() const { return box.has_value(); }
};

template <BoxExpert... E>
class BoxTracker {
  static_assert(sizeof...(E) >= 1 && sizeof...(E) <= 32, "otrack::BoxTracker: 1 to 32 experts");

 public:
  explicit BoxTracker(E... experts) : BoxTracker(BoxTrackerOptions{}, std::move(experts)...) {}
  explicit BoxTracker(BoxTrackerOptions options, E... experts) : options_(options), experts_(std::move(experts)...) {}

  // Starts (or restarts) the track on `box` in the next frame, as a detection scoring 1.
  void start(const Box& box) { start_ = box; }

  TrackedBox process(const BgrFrame& f) {
    TrackedBox out;
    out.stamp = f.stamp;
    if (f.stamp.bad_frame || f.image.empty()) {  // nothing to see: lost, the track's state kept
      return out;
    }
    std::swap(grey_, previous_grey_);
    cv::cvtColor(f.image.mat(), grey_, cv::COLOR_BGR2GRAY);
    if (previous_grey_.size() != grey_.size()) previous_grey_.release();
    const BoxFrame bf{f, grey_, previous_grey_, last_, last_ && undetected_ < options_.regate_frames};

    std::optional<BoxAnswer> detection;
    if (start_) detection = pote_answer(*std::exchange(start_, std::nullopt));
    std::array<std::optional<BoxAnswer>, sizeof...(E)> followed{};
    std::size_t detection_expert = sizeof...(E);
    for_each([&]<std::size_t K>(auto& e) {
      if constexpr (BoxDetector<std::remove_cvref_t<decltype(e)>>) {
        std::optional<BoxAnswer> d = e.detect(bf);
        if (!d || !finite_answer(*d) || !(d->score >= options_.min_score) || (bf.gated && iou(d->box, *last_) <= 0.0)) return;
        if (!detection || d->score > detection->score) {
          detection = d;
          detection_expert = K;
        }
      } else {
        if (last_) {
          followed[K] = e.follow(bf);
          if (followed[K] && !finite_answer(*followed[K])) followed[K].reset();
        }
      }
    });

    if (!detection && !last_) return out;  // no track, and nothing to start one
    std::optional<Box> box;
    if (detection) {
      box = detection->box;
      size_ = {detection->box.w, detection->box.h};
      undetected_ = 0;
      out.detected = true;
      if (detection_expert < sizeof...(E)) out.answered |= 1u << detection_expert;
    } else if (++undetected_ > options_.max_frames_undetected && options_.max_frames_undetected > 0) {
      drop();
      return out;
    }
    if (options_.fusion == BoxFusion::product) {
      StaticVector<Gaussian2, sizeof...(E) + 1> experts;
      // The reference the followers must agree with: the detection, or without one the most
      // certain follower (its record included), so that two followers that part ways are
      // not averaged into a box neither of them saw.
      std::array<std::optional<Gaussian2>, sizeof...(E)> follower{};
      for (std::size_t k = 0; k < followed.size(); ++k)
        if (followed[k]) follower[k] = gaussian(*followed[k], k);
      std::optional<Gaussian2> reference;
      if (detection) experts.push_back(*(reference = gaussian(*detection, sizeof...(E))));
      else if (options_.split_followers)
        for (const auto& g : follower)  // ties: the first in the pack
          if (g && (!reference || g->covariance.determinant() < reference->covariance.determinant())) reference = g;
      for (std::size_t k = 0; k < follower.size(); ++k)
        if (follower[k]) {
          // A follower that the reference contradicts beyond both their uncertainties (99 %
          // of a 2-D Gaussian) has lost the tool: it sits this frame out of the product.
          if (reference && !agree(*follower[k], *reference)) continue;
          experts.push_back(*follower[k]);
          out.answered |= 1u << k;
        }
      if (const auto g = product_of_experts<2>(std::span<const Gaussian2>(experts.begin(), experts.size()))) {
        out.centre = g;
        box = Box{g->mean.x() - 0.5 * size_[0], g->mean.y() - 0.5 * size_[1], size_[0], size_[1]};
      }
    } else if (!detection) {
      for (std::size_t k = 0; k < followed.size() && !box; ++k)
        if (followed[k]) {
          box = followed[k]->box;
          out.answered |= 1u << k;
        }
    }
    if (!box) {  // every follower abstained and no detection: lost
      drop();
      return out;
    }
    if (!out.centre) out.centre = box_gaussian(*box);
    if (detection)  // each follower's record against the detection
      for (std::size_t k = 0; k < followed.size(); ++k)
        if (followed[k]) {
          const Eigen::Vector2d e(followed[k]->box.cx() - detection->box.cx(), followed[k]->box.cy() - detection->box.cy());
          const Eigen::Matrix2d ee = e * e.transpose();
          // The first error blends into PoTE's eq. 4 prior rather than replacing it: one
          // lucky match must not make a follower look exact.
          const Eigen::Matrix2d before = errors_[k] ? *errors_[k] : box_gaussian(followed[k]->box).covariance;
          errors_[k] = (1.0 - options_.error_memory) * before + options_.error_memory * ee;
        }

    // Followers take the settled box; on a detection, those that disagree or drift start afresh.
    for_each([&]<std::size_t K>(auto& e) {
      if constexpr (BoxFollower<std::remove_cvref_t<decltype(e)>>) {
        const bool reseed = detection && (!followed[K] || e.drifting() || iou(followed[K]->box, detection->box) < options_.reseed_iou);
        if (reseed) {
          e.reseed(bf, *box);
          ++reseeds_;
        } else if constexpr (requires { e.relocate(*box); }) {
          e.relocate(*box);
        }
      }
    });
    last_ = box;
    out.box = box;
    return out;
  }

  template <std::size_t K>
  auto& expert() { return std::get<K>(experts_); }
  [[nodiscard]] std::size_t reseeds() const { return reseeds_; }  // followers re-seeded so far

 private:
  // An answer as a Gaussian over the box centre (`follower`: its index in the pack, or the
  // pack's size for a detection), with the covariance options_.uncertainty asks for.
  Gaussian2 gaussian(const BoxAnswer& a, std::size_t follower) const {
    if (options_.uncertainty == BoxUncertainty::box_size) return box_gaussian(a.box);
    Gaussian2 g;
    g.mean = {a.box.cx(), a.box.cy()};
    g.covariance = a.covariance;
    if (options_.uncertainty == BoxUncertainty::learned && follower < sizeof...(E))
      g.covariance += errors_[follower] ? *errors_[follower] : box_gaussian(a.box).covariance;
    return g;
  }

  // Two experts within both their uncertainties of each other (options_.max_disagreement).
  bool agree(const Gaussian2& a, const Gaussian2& b) const {
    const Eigen::Vector2d e = a.mean - b.mean;
    return e.dot((a.covariance + b.covariance).ldlt().solve(e)) <= options_.max_disagreement;
  }

  void drop() {
    last_.reset();
    undetected_ = 0;
  }

  template <class F>
  void for_each(F&& f) {
    [&]<std::size_t... K>(std::index_sequence<K...>) {
      (f.template operator()<K>(std::get<K>(experts_)), ...);
    }(std::make_index_sequence<sizeof...(E)>{});
  }

  BoxTrackerOptions options_;
  std::tuple<E...> experts_;
  cv::Mat grey_, previous_grey_;
  std::optional<Box> last_, start_;
  std::array<double, 2> size_{0.0, 0.0};
  std::array<std::optional<Eigen::Matrix2d>, sizeof...(E)> errors_{};  // followers' records (learned)
  int undetected_ = 0;
  std::size_t reseeds_ = 0;
};

}  // namespace otrack
