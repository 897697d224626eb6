#pragma once
// Rendered frames of a synthetic scene, each with its exact ground truth: the way otrack
// measures its own accuracy.
//
// Per frame, the static background (clutter drawn in once) is copied with the brightness
// gain and a shifted slice of a precomputed noise field, in one pass. Then only the pixels
// near markers and occluders are ray-traced, through a per-pixel ray map made once: a ray
// meets the nearest sphere (ambient + Lambert shading) or plane (an ArUco texture, an
// occluder). Rays go through pixel corners first; a pixel whose four corners see the same
// surface takes their colour, a pixel crossed by an edge is supersampled (16 samples), so
// it holds the area coverage, which is what gives sub-pixel centroids and corners their
// meaning. 4x4 blocks that provably hold no edge are decided from their corners alone.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <otrack/core/camera.hpp>
#include <otrack/core/concepts.hpp>
#include <otrack/core/config.hpp>
#include <otrack/core/frame.hpp>
#include <otrack/core/static_vector.hpp>
#include <otrack/synth/detail/aruco_texture.hpp>
#include <otrack/synth/detail/background.hpp>
#include <otrack/synth/detail/random.hpp>
#include <otrack/synth/detail/ray_map.hpp>
#include <otrack/synth/scene.hpp>

namespace otrack {

namespace detail {

inline constexpr int kMaxBlurSamples = 8;
inline constexpr int kSupersample = 4;  // per axis, in pixels crossed by an edge
inline constexpr int kBlock = 4;        // pixels per side of a block decided from its corners
inline constexpr std::size_t kMaxSceneObjects = kMaxSceneSpheres + kMaxScenePlanes;

struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // [x0, x1) x [y0, y1)
  [[nodiscard]] bool empty() const { return x1 <= x0 || y1 <= y0; }
  [[nodiscard]] bool overlaps(const PixelRect& o) const {
    return !empty() && !o.empty() && x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1;
  }
  void unite(const PixelRect& o) {
    if (o.empty()) return;
    if (empty()) {
      *this = o;
      return;
    }
    x0 = std::min(x0, o.x0);
    y0 = std::min(y0, o.y0);
    x1 = std::max(x1, o.x1);
    y1 = std::max(y1, o.y1);
  }
};

// How a sphere tool looks: its brightest colour and the share an unlit part keeps.
struct SphereLook {
  Eigen::Vector3d bgr_top = Eigen::Vector3d::Zero();
  double ambient = 0.5;
};

// The middle of the HSV range, at a brightness that leaves room below: Lambert shading
// scales B, G and R together, which keeps hue and saturation and moves V only, so V in
// [V_min, V_top] (both inside the range, with margins for noise) keeps every shaded pixel
// inside the range.
inline SphereLook sphere_look(const HsvRange& c, double ambient) {
  const double h_lo = c.low[0], h_hi = c.high[0];
  const double h = h_lo <= h_hi ? 0.5 * (h_lo + h_hi) : std::fmod(0.5 * (h_lo + h_hi + 180.0), 180.0);
  const double s = 0.5 * (c.low[1] + c.high[1]);
  const double v_lo = c.low[2], v_hi = c.high[2], range = v_hi - v_lo;
  const double v_top = v_hi - 0.1 * range, v_min = v_lo + 0.25 * range;
  // Once, in float: OpenCV's float HSV has H in degrees, S and V in 0..1.
  cv::Mat hsv(1, 1, CV_32FC3, cv::Scalar(2.0 * h, s / 255.0, 1.0)), bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  const cv::Vec3f b = bgr.at<cv::Vec3f>(0, 0);
  SphereLook look;
  look.bgr_top = Eigen::Vector3d(b[0], b[1], b[2]) * v_top;
  look.ambient = ambient >= 0.0 ? ambient : v_min / v_top;
  return look;
}

// What a pixel corner sees: a class per surface (and per ArUco cell colour), the convex
// piece of that surface it lies in (an ArUco cell; 0 otherwise), its colour, and where its
// ray is in normalised coordinates.
struct CornerSample {
  int cls = 0;
  int cell = 0;
  Eigen::Vector3f bgr = Eigen::Vector3f::Zero();
  Eigen::Vector2f n = Eigen::Vector2f::Zero();
};

// A conservative outline of one object in normalised coordinates, to prove that a block of
// pixels cannot see it: a cone (sphere) or a convex polygon (plane; a disc by its square).
struct ObjectBounds {
  bool valid = false;
  bool sphere = false;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double cos_a = 1.0, sin_a = 0.0;
  std::array<Eigen::Vector3d, 4> lines{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                       Eigen::Vector3d::Zero(),
                                       Eigen::Vector3d::Zero()};  // a x + b y + c >= 0 inside, (a, b) unit

  // No ray within rho (normalised units) of n can meet the object.
  [[nodiscard]] bool misses(const Eigen::Vector2d& n, double rho) const {
    if (!valid) return false;
    if (sphere) {
      // Angle to the axis beyond the cone's half-angle plus rho (rho bounds the angle):
      // cos(a + rho) >= cos a (1 - rho^2 / 2) - sin a rho.
      const double cos_phi = Eigen::Vector3d(n.x(), n.y(), 1.0).normalized().dot(axis);
      return cos_phi < cos_a * (1.0 - 0.5 * rho * rho) - sin_a * rho;
    }
    for (const Eigen::Vector3d& l : lines)
      if (l.x() * n.x() + l.y() * n.y() + l.z() < -rho) return true;
    return false;
  }
};

// The nearest surface along a ray.
struct Hit {
  int object = -1;  // spheres first, then planes; -1: background
  double s = kNoHit;
  double u = 0.0, v = 0.0;  // plane coordinates
};

}  // namespace detail

class SyntheticSource {
 public:
  // Renders camera `camera` of the scene's rig (frame stamps carry it as camera_id).
  explicit SyntheticSource(SceneConfig config, int camera = 0);

  SyntheticSource(const SyntheticSource&) = delete;  // the frame buffer is not to be shared
  SyntheticSource& operator=(const SyntheticSource&) = delete;
  SyntheticSource(SyntheticSource&&) = default;
  SyntheticSource& operator=(SyntheticSource&&) = default;

  // The next frame, or nothing after frame_count frames. The frame views an internal
  // buffer that the next call overwrites.
  std::optional<Frame<Bgr8>> next() {
    if (next_frame_ >= config_.frame_count) return std::nullopt;
    return render(next_frame_++);
  }

  // Any frame, out of order (next() carries on where it was).
  Frame<Bgr8> render(std::uint64_t frame);

  // Frame `frame` is the next one next() returns.
  void seek(std::uint64_t frame) { next_frame_ = frame; }

  // The truth of the frame last returned by next() or render().
  [[nodiscard]] const FrameTruth& truth() const { return truth_; }
  [[nodiscard]] const SceneConfig& config() const { return config_; }
  [[nodiscard]] const CameraModel& camera() const { return camera_; }
  [[nodiscard]] int camera_index() const { return camera_index_; }
  [[nodiscard]] std::uint64_t frame_count() const { return config_.frame_count; }
  // The static background, distractors included, before gain and noise.
  [[nodiscard]] const cv::Mat& background() const { return background_; }

 private:
  [[nodiscard]] std::size_t frame_bytes() const { return static_cast<std::size_t>(width_) * height_ * 3; }

  void make_background(const detail::SphereLook& colour_look);

  // Where the markers pass over the whole sequence (so distractors keep off it).
  void mark_tool_path(cv::Mat& keep_out) const;

  // frame = saturate(gain * background + noise[offset ..]): one pass over the image.
  void base_pass(double gain, std::size_t noise_offset);

  // Pixels that object j may cover: the bounding box of its outline in normalised
  // coordinates, clipped to the view, pushed through the lens model, plus a margin.
  [[nodiscard]] detail::PixelRect object_rect(const detail::SceneGeometry& g, std::size_t j) const;

  [[nodiscard]] static detail::Hit trace(const Eigen::Vector3d& d, const detail::SceneGeometry& g,
                                         std::span<const int> candidates);

  // A class per surface (and per ArUco cell colour): where the classes at a pixel's four
  // corners agree, no edge crosses the pixel.
  [[nodiscard]] int classify(const detail::Hit& h, const Eigen::Vector3d& d, const detail::SceneGeometry& g,
                             int& cell) const;

  // The colour a ray brings back from its hit (before gain), BGR 0..255. `cls`: the class
  // of a pixel no edge crosses (an ArUco cell is then all black or all white), or -1.
  [[nodiscard]] Eigen::Vector3d shade(const detail::Hit& h, const Eigen::Vector3d& d,
                                      const detail::SceneGeometry& g, int cls = -1) const;

  // What the ray through pixel corner (x - 1/2, y - 1/2) sees.
  [[nodiscard]] detail::CornerSample corner(int x, int y, const detail::SceneGeometry& g,
                                            std::span<const int> candidates) const;

  // Adds (gain-scaled, noise, rounding) the sum of `samples` colours of pixel (x, y).
  void write_pixel(int x, int y, const Eigen::Vector3d& sum, int samples, double gain,
                   const std::int8_t* noise);

  // Renders a rectangle in blocks of 4x4 pixels, from rays through the block corners:
  //  - a block no candidate can reach (proved from the outlines) is left as background;
  //  - a block whose corners all see one convex piece (a sphere, an ArUco cell), with no
  //    other candidate able to reach it, lies inside that piece: its colours are
  //    interpolated from the corners (shading is smooth; same hue and saturation);
  //  - any other block goes pixel by pixel: a pixel whose four corners see one surface
  //    takes their mean colour, a pixel crossed by an edge is supersampled.
  void render_rect(const detail::PixelRect& r, std::span<const int> candidates, int samples, double gain,
                   std::size_t noise_offset);

  // One block, pixel by pixel (see render_rect).
  void render_block(int bx, int by, int bw, int bh, int bi,
                    const std::array<detail::CornerSample*, detail::kMaxBlurSamples>& top,
                    const std::array<detail::CornerSample*, detail::kMaxBlurSamples>& bottom,
                    std::span<const int> candidates, int samples, double gain, const std::int8_t* noise);

  // The outlines of every object at every sub-frame instant of this frame.
  void compute_bounds(int samples);

  SceneConfig config_;
  int camera_index_ = 0;
  CameraModel camera_;
  int width_ = 0;
  int height_ = 0;
  detail::SceneLayout layout_;
  detail::ViewLimits limits_;
  detail::RayMap rays_;
  std::vector<std::vector<detail::SphereLook>> looks_;       // per tool, per sphere
  std::vector<std::vector<detail::ArucoTexture>> textures_;  // per tool, per marker
  cv::Mat background_;
  std::vector<std::int8_t> noise_;
  cv::Mat frame_;
  std::vector<detail::SceneGeometry> geometry_;
  std::vector<detail::CornerSample> coarse_rows_;
  std::vector<StaticVector<detail::ObjectBounds, detail::kMaxSceneObjects>> bounds_;  // per sub-frame instant
  StaticVector<detail::PixelRect, detail::kMaxSceneObjects> rects_;
  FrameTruth truth_;
  std::uint64_t next_frame_ = 0;
};

static_assert(Source<SyntheticSource>);
static_assert(!std::is_polymorphic_v<SyntheticSource>);

}  // namespace otrack

#if OTRACK_HEADER_DEFINITIONS
#include <otrack/synth/detail/synthetic_source_impl.hpp>
#endif
