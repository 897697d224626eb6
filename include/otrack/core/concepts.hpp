#pragma once
// The roles a stage can play, one requirement each, so that a compile error names
// the requirement that failed.

#include <array>
#include <concepts>
#include <cstddef>
#include <optional>
#include <type_traits>
#include <utility>

#include <otrack/core/frame.hpp>
#include <otrack/core/pose.hpp>

namespace otrack {

// Observation sets opt in with a tag (as stdexec's senders do), so that any value type
// can be one without deriving from anything.
struct observation_tag {};

namespace detail {
template <class T>
struct is_optional_frame : std::false_type {};
template <PixelFormat F>
struct is_optional_frame<std::optional<Frame<F>>> : std::true_type {};
// A bundle: the frames of N cameras at one instant (a rig's source; core/branches.hpp).
template <PixelFormat F, std::size_t N>
struct is_optional_frame<std::optional<std::array<Frame<F>, N>>> : std::true_type {};
}  // namespace detail

template <class T>
concept OptionalFrame = detail::is_optional_frame<std::remove_cvref_t<T>>::value;

template <class T>
concept ObservationSet =
    std::same_as<typename std::remove_cvref_t<T>::observation_concept, observation_tag>;

template <class T>
concept NonVoid = !std::is_void_v<T>;

// A source hands out frames until it has none left: next() returns std::optional<Frame<F>>
// (or, for a rig, std::optional<std::array<Frame<F>, N>>: one frame per camera).
template <class S>
concept Source = requires(S& s) {
  { s.next() } -> OptionalFrame;
};

// A stage turns its input into a new value: process(const In&) returns it.
template <class S, class In>
concept StageFor = requires(S& s, const In& in) {
  { s.process(in) } -> NonVoid;
};

// A thresholder classifies the pixels of a frame of format F into a mask.
template <class S, class F>
concept Thresholder = requires(S& s, const Frame<F>& frame) {
  { s.process(frame) } -> std::same_as<MaskFrame>;
};

// A marker extractor turns an image or a mask (In) into an observation set.
template <class S, class In>
concept MarkerExtractor = requires(S& s, const In& in) {
  { s.process(in) } -> ObservationSet;
};

// A pose estimator turns observations (Obs) into a tool pose.
template <class S, class Obs>
concept PoseEstimator = requires(S& s, const Obs& obs) {
  { s.process(obs) } -> std::same_as<ToolPose>;
};

// A filter turns a raw tool pose into a filtered one.
template <class S>
concept PoseFilter = requires(S& s, const ToolPose& pose) {
  { s.process(pose) } -> std::same_as<ToolPose>;
};

// A sink looks at a value and passes it on unchanged: consume(const T&).
template <class S, class T>
concept Sink = requires(S& s, const T& value) { s.consume(value); };

// A classifier says, one pixel at a time, whether a pixel belongs to a marker.
template <class C, class F>
concept PixelClassifier = requires(const C& c, const std::uint8_t* pixel) {
  { c.classify(pixel) } -> std::convertible_to<bool>;
};

// An extractor that can take the thresholder's pixel classes directly, in one pass,
// instead of a written mask: process_fused(in, thresholder).
template <class Extract, class Threshold, class In>
concept FusesWith = requires(Extract& e, Threshold& t, const In& in) {
  { e.process_fused(in, t) } -> NonVoid;
};

// The optional lifecycle members of MOTT's three phases.
template <class S>
concept HasInitialize = requires(S& s) { s.initialize(); };
template <class S>
concept HasFinalize = requires(S& s) { s.finalize(); };

template <Source S>
using source_frame_t = typename std::remove_cvref_t<decltype(std::declval<S&>().next())>::value_type;

template <class S, class In>
using stage_output_t = std::remove_cvref_t<decltype(std::declval<S&>().process(std::declval<const In&>()))>;

}  // namespace otrack
