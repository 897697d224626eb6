#pragma once
// Where an accuracy metric gets the truth of a frame from: a provider.
//
// A provider is a table, std::vector<FrameTruth> (the metric holds it) or
// std::span<const FrameTruth> (the caller keeps it), looked up by Stamp::sequence; or any
// callable `provider(std::uint64_t sequence)` returning a FrameTruth, or a
// std::optional<FrameTruth> for frames it may have no truth for. Truths come from a
// synthetic scene (scene_truths, in synth/scene.hpp) or from files (truths_from_tum).

#include <algorithm>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <type_traits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <otrack/io/tum_writer.hpp>
#include <otrack/core/truth.hpp>

namespace otrack {

namespace detail {
// A table of truths held by the metric (a vector) or viewed (a span: the caller keeps it).
template <class T>
struct is_truth_table : std::false_type {};
template <class A>
struct is_truth_table<std::vector<FrameTruth, A>> : std::true_type {};
template <>
struct is_truth_table<std::span<const FrameTruth>> : std::true_type {};
}  // namespace detail

template <class P>
concept TruthCallable = requires(P& p, std::uint64_t sequence) {
  { p(sequence) } -> std::convertible_to<FrameTruth>;
};
template <class P>
concept OptionalTruthCallable = requires(P& p, std::uint64_t sequence) {
  { p(sequence) } -> std::same_as<std::optional<FrameTruth>>;
};

template <class P>
concept TruthProvider = detail::is_truth_table<P>::value || TruthCallable<P> || OptionalTruthCallable<P>;

// The truth of frame `sequence` in a table: by index when the table has one truth per frame
// from 0 (the usual case), otherwise by binary search on sequence (the table sorted by it).
// nullptr if it has none.
inline const FrameTruth* find_truth(std::span<const FrameTruth> table, std::uint64_t sequence) {
  if (sequence < table.size() && table[sequence].sequence == sequence) return &table[sequence];
  const auto it = std::lower_bound(table.begin(), table.end(), sequence,
                                   [](const FrameTruth& t, std::uint64_t s) { return t.sequence < s; });
  return it != table.end() && it->sequence == sequence ? &*it : nullptr;
}

// Truths of one tool from a ground-truth trajectory (e.g. a scene's groundtruth.tum): line i
// is frame i. `fully_visible[i]` says whether every marker was seen in frame i (from the
// scene's visibility file); empty: every frame counts as fully visible.
inline std::vector<FrameTruth> truths_from_tum(std::span<const TumPose> poses, const Eigen::Vector3d& tip_tool,
                                               const std::vector<bool>& fully_visible = {}) {
  std::vector<FrameTruth> truths;
  truths.reserve(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    FrameTruth f;
    f.timestamp = poses[i].timestamp;
    f.sequence = i;
    ToolTruth t;
    t.T_camera_tool = poses[i].T;
    t.tip_camera = poses[i].T * tip_tool;
    t.marker_count = 1;  // one stand-in marker: all or nothing, which is what is known
    t.fully_visible = fully_visible.empty() || (i < fully_visible.size() && fully_visible[i]);
    t.visible_mask = t.partly_visible_mask = t.fully_visible ? 1u : 0u;
    f.tools.push_back(t);
    truths.push_back(f);
  }
  return truths;
}

}  // namespace otrack
