// The control: a well-formed pipeline compiles with the same flags, so the failures
// above fail for the reason they name and not because the harness is broken.
// expect-success
#include <optional>

#include <otrack/core/pipeline.hpp>
#include <otrack/markers/blobs.hpp>
#include <otrack/threshold/hsv_threshold.hpp>

struct Frames {
  std::optional<otrack::BgrFrame> next() { return std::nullopt; }
};

int main() {
  auto p = otrack::make_pipeline(Frames{}, otrack::HsvThreshold{{}}, otrack::Blobs{});
  static_assert(std::is_same_v<decltype(p)::output_type, otrack::BlobObservations>);
  p.run();
}
