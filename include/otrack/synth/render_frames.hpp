#pragma once
// A synthetic scene's frames rendered on oneTBB's threads, for writing a scene to disk
// (synth/scene_files.hpp, synth/instrument_source.hpp). A source's render(i) depends on i
// alone (its noise is seeded by the frame, its buffers are rewritten), so each thread
// renders with a source of its own and the frames come out as a single source renders
// them, byte for byte. The instrument's frames take some 0.2 s each: a scene renders about
// as many times faster as there are cores.
//
//   const std::vector<FrameTruth> truths = render_frames(
//       frames, [&] { return InstrumentSource(scene); },
//       [&](std::uint64_t i, const cv::Mat& image) { cv::imwrite(name(i), image); });

#include <concepts>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include <opencv2/core.hpp>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <otrack/core/frame.hpp>
#include <otrack/core/truth.hpp>

namespace otrack {

namespace detail {
// A frame's file name in a scene folder (formats.md, "Recorded input"): frame_00042.png.
inline std::string frame_file_name(std::uint64_t i) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%05llu.png", static_cast<unsigned long long>(i));
  return name;
}
}  // namespace detail

// Renders frames 0 .. frames-1; save(i, image) is called from the rendering threads, for the
// frames in any order (the image is the thread's buffer, valid during the call). Returns
// each frame's truth, in frame order. An exception from a source or from save() stops the
// rendering and is rethrown here.
template <class MakeSource, class Save>
  requires std::invocable<Save&, std::uint64_t, const cv::Mat&>
std::vector<FrameTruth> render_frames(std::uint64_t frames, MakeSource&& make_source, Save&& save) {
  using Source = std::remove_cvref_t<std::invoke_result_t<MakeSource&>>;
  if (frames == 0) {
    (void)make_source();  // a scene a source refuses is refused with no frame to render, too
    return {};
  }
  std::vector<FrameTruth> truths(frames);
  tbb::enumerable_thread_specific<std::optional<Source>> sources;
  tbb::parallel_for(tbb::blocked_range<std::uint64_t>(0, frames, 1), [&](const tbb::blocked_range<std::uint64_t>& range) {
    // Isolated: OpenCV runs its own parallel loops on oneTBB too (a background's resize), and
    // a thread waiting in one must not take up another range with this thread's source.
    tbb::this_task_arena::isolate([&] {
      std::optional<Source>& source = sources.local();
      if (!source) source.emplace(make_source());
      for (std::uint64_t i = range.begin(); i != range.end(); ++i) {
        const Frame<Bgr8> frame = source->render(i);
        save(i, frame.image.mat());
        truths[i] = source->truth();
      }
    });
  });
  return truths;
}

}  // namespace otrack
