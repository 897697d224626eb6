#pragma once
// A synthetic scene: cameras, tools, how they move and what gets in their way, and the exact
// ground truth of any frame, worked out from the geometry alone (no rendering needed).
//
// Frames: the trajectory lives in the rig (reference) frame; camera c sees
// T_camera_tool = rig[c].T_camera_rig() * T_rig_tool(t). Millimetres, seconds.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/aruco/dictionary.hpp>

#include <otrack/core/camera.hpp>
#include <otrack/core/static_vector.hpp>
#include <otrack/core/tool.hpp>
#include <otrack/core/tool_box.hpp>
#include <otrack/core/truth.hpp>
#include <otrack/io/aruco_dictionary.hpp>
#include <otrack/synth/trajectory.hpp>

namespace otrack {

// Frames [begin, end).
struct FrameRange {
  std::uint64_t begin = 0;
  std::uint64_t end = 0;
  [[nodiscard]] constexpr bool contains(std::uint64_t frame) const { return frame >= begin && frame < end; }
};

enum class OccluderShape : std::uint8_t { disc, bar };

// A flat grey object held in front of some markers of one tool while `frames` last. It sits
// on the lines from the rig origin (or from camera `camera` of the rig: a hand in front of
// that camera) to those markers and moves with the tool, so it keeps hiding the same
// markers from there; other cameras of a rig see past it as the geometry says.
struct Occluder {
  FrameRange frames;
  int tool = 0;
  std::uint32_t covers = 0x1;  // markers it is put in front of, bit i = marker i
  OccluderShape shape = OccluderShape::disc;
  double radius = 14.0;    // disc radius or bar half-width, mm
  double length = 0.0;     // bar: extra length beyond the covered markers, mm
  double standoff = 60.0;  // from the markers toward the rig origin, mm
  std::array<std::uint8_t, 3> bgr{120, 120, 120};
  int camera = -1;         // the camera it hides the markers from; -1: the rig origin
};

struct MotionBlur {
  bool enabled = false;
  int samples = 4;        // sub-frame renders averaged (1..8)
  double exposure = 0.5;  // shutter open time as a share of the frame interval
};

// A gain on the whole image, linear from the first frame to the last (lighting drift).
struct BrightnessRamp {
  double first = 1.0;
  double last = 1.0;
  [[nodiscard]] double gain(std::uint64_t frame, std::uint64_t frame_count) const {
    if (frame_count <= 1) return first;
    return first + (last - first) * static_cast<double>(frame) / static_cast<double>(frame_count - 1);
  }
};

struct Lighting {
  // Toward the light, camera frame; zero: a ring light around the lens (the light comes
  // from the camera at every point, as on most tracking cameras).
  Eigen::Vector3d to_light = Eigen::Vector3d::Zero();
  // Share of the brightest value that an unlit part keeps. Negative: chosen from each
  // tool's HSV range so that every shaded sphere pixel stays inside it, so the thresholded
  // silhouette is the true silhouette.
  double ambient = -1.0;
};

struct Background {
  std::string image_path;  // empty: a built-in smooth low-saturation texture
};

// Static clutter in the background, the kind a marker detector must reject.
struct Distractors {
  int color_bars = 0;           // elongated bars in the sphere colour
  int color_squares = 0;        // big squares in the sphere colour
  int black_squares = 0;        // black squares with a white rim, solid or hollow: no ArUco code
  bool avoid_tool_path = true;  // keep them off the image area the markers sweep
};

// A simulated inertial sensor on tool 0 (synth/imu_simulation.hpp): gyro and accelerometer
// with white noise and a slowly walking bias, in the IMU's axes (the tool's T_tool_imu).
// The default noise is a good consumer MEMS part's (BMI088 class).
struct SceneImu {
  double rate_hz = 0.0;                   // 0: no IMU; 100 to 1000 Hz
  double gyro_noise_density = 2.0e-4;     // rad/s/sqrt(Hz)
  double accel_noise_density = 2.0e-3;    // m/s^2/sqrt(Hz)
  double gyro_bias_walk = 2.0e-5;         // rad/s^2/sqrt(Hz)
  double accel_bias_walk = 2.0e-4;        // m/s^3/sqrt(Hz)
  Eigen::Vector3d gyro_bias{0.004, -0.003, 0.005};  // rad/s at the start
  Eigen::Vector3d accel_bias{0.06, -0.04, 0.08};    // m/s^2 at the start
  // Gravity in the rig frame, m/s^2: a camera pitched 30 deg down (image y is down).
  Eigen::Vector3d gravity_rig{0.0, 9.80665 * 0.8660254037844386, 9.80665 * 0.5};
};

struct SceneConfig {
  std::vector<CameraModel> rig;  // rig[c].T_camera_rig(): identity for a single camera
  std::vector<Tool> tools;       // at most 4, at most 32 markers each
  std::uint64_t frame_count = 100;
  double fps = 30.0;
  std::uint64_t seed = 1;
  double noise_sigma = 0.0;  // grey levels, Gaussian, per channel
  MotionBlur motion_blur;
  BrightnessRamp brightness;
  Lighting lighting;
  std::vector<Occluder> occluders;
  TrajectoryConfig motion;             // shape of the motion (its own spans in seconds)
  std::vector<FrameRange> still;       // the tools hold still over these frames
  std::vector<FrameRange> leave_view;  // the tools are out of view over these frames
  Background background;
  Distractors distractors;
  double aruco_quiet_zone = 1.0;  // white rim around an ArUco marker, in marker cells
  SceneImu imu;                   // on tool 0; off unless imu.rate_hz > 0

  [[nodiscard]] double timestamp(std::uint64_t frame) const { return static_cast<double>(frame) / fps; }
  // Tool k's motion in the rig frame.
  [[nodiscard]] Trajectory trajectory(std::size_t tool) const;
  // Ground truth of a frame in one camera, from geometry alone.
  [[nodiscard]] FrameTruth truth(std::uint64_t frame, int camera = 0) const;
  // Throws std::invalid_argument saying what is wrong.
  void validate() const;
};

namespace detail {

inline constexpr std::size_t kMaxSceneTools = 4;
inline constexpr std::size_t kMaxToolMarkers = 32;
inline constexpr std::size_t kMaxSceneSpheres = kMaxSceneTools * kMaxToolMarkers;
inline constexpr std::size_t kMaxScenePlanes = 64;
inline constexpr double kNoHit = std::numeric_limits<double>::infinity();

// Cells across a marker: its code bits plus the one-cell black border.
inline int aruco_grid_cells(const ArucoMarker& m) {
  return cv::aruco::getPredefinedDictionary(aruco_dictionary_id(m.dictionary))->markerSize + 2;
}

// Half side of the printed square, white quiet zone included.
inline double aruco_half_extent(const ArucoMarker& m, double quiet_zone_cells) {
  return 0.5 * m.size + quiet_zone_cells * m.size / aruco_grid_cells(m);
}

struct SphereItem {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // camera frame
  double radius = 0.0;
  int tool = 0;
  int marker = 0;
};

enum class PlaneKind : std::uint8_t { aruco, disc, bar };

// A flat object: an ArUco marker (with its quiet zone) or an occluder. Points
// origin + u ex + v ey; normal = ex x ey (a marker's +Z).
struct PlaneItem {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d ex = Eigen::Vector3d::UnitX();
  Eigen::Vector3d ey = Eigen::Vector3d::UnitY();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double half_x = 0.0;  // disc: the radius
  double half_y = 0.0;
  PlaneKind kind = PlaneKind::aruco;
  int tool = -1;
  int marker = -1;
  int occluder = -1;
};

// Everything solid in front of one camera at one instant, in that camera's frame.
struct SceneGeometry {
  StaticVector<Eigen::Isometry3d, kMaxSceneTools> T_camera_tool;
  StaticVector<SphereItem, kMaxSceneSpheres> spheres;
  StaticVector<PlaneItem, kMaxScenePlanes> planes;
  void clear() {
    T_camera_tool.clear();
    spheres.clear();
    planes.clear();
  }
};

// What stays fixed for a whole scene, worked out once.
struct SceneLayout {
  std::vector<Trajectory> trajectories;
  std::vector<std::vector<double>> aruco_half;  // [tool][marker], quiet zone included
};

// The ray s * d (d need not be unit) first enters the sphere at s; kNoHit if it misses.
inline double hit_sphere(const Eigen::Vector3d& d, const SphereItem& s) {
  const double a = d.squaredNorm();
  const double b = d.dot(s.centre);
  const double c = s.centre.squaredNorm() - s.radius * s.radius;
  const double disc = b * b - a * c;
  if (disc < 0.0) return kNoHit;
  const double q = (b - std::sqrt(disc)) / a;
  return q > 0.0 ? q : kNoHit;
}

// The ray s * d meets the plane object at s, at (u, v) in its own axes; kNoHit if it misses.
inline double hit_plane(const Eigen::Vector3d& d, const PlaneItem& p, double& u, double& v) {
  const double den = p.normal.dot(d);
  if (std::abs(den) < 1e-12) return kNoHit;
  const double s = p.normal.dot(p.origin) / den;
  if (!(s > 0.0)) return kNoHit;
  const Eigen::Vector3d q = s * d - p.origin;
  u = p.ex.dot(q);
  v = p.ey.dot(q);
  if (p.kind == PlaneKind::disc) {
    if (u * u + v * v > p.half_x * p.half_x) return kNoHit;
  } else if (std::abs(u) > p.half_x || std::abs(v) > p.half_y) {
    return kNoHit;
  }
  return s;
}

inline Eigen::Vector3d marker_position(const Tool& tool, std::size_t i) {
  return tool.kind == MarkerKind::spheres ? tool.spheres.points[i]
                                          : tool.aruco[i].T_tool_marker.translation();
}

inline std::size_t marker_count(const Tool& tool) {
  return tool.kind == MarkerKind::spheres ? tool.spheres.points.size() : tool.aruco.size();
}

// The point the motion steers (markers' centre) and how far the markers reach from it.
inline std::pair<Eigen::Vector3d, double> tool_extent(const Tool& tool,
                                                      const std::vector<double>& aruco_half) {
  const std::size_t n = marker_count(tool);
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) c += marker_position(tool, i);
  if (n > 0) c /= static_cast<double>(n);
  double r = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double reach =
        tool.kind == MarkerKind::spheres ? tool.spheres.radius : aruco_half[i] * std::sqrt(2.0);
    r = std::max(r, (marker_position(tool, i) - c).norm() + reach);
  }
  return {c, r};
}

inline SceneLayout scene_layout(const SceneConfig& cfg) {
  cfg.validate();
  SceneLayout layout;
  for (std::size_t k = 0; k < cfg.tools.size(); ++k) {
    layout.trajectories.push_back(cfg.trajectory(k));
    std::vector<double> halves;
    for (const ArucoMarker& m : cfg.tools[k].aruco)
      halves.push_back(aruco_half_extent(m, cfg.aruco_quiet_zone));
    layout.aruco_half.push_back(std::move(halves));
  }
  return layout;
}

// Places an occluder for this instant (rig frame) and appends it to g in camera frame.
// `eye`: where (rig frame) it hides the markers from.
inline void place_occluder(const Occluder& o, int index, const Tool& tool,
                           const Eigen::Isometry3d& T_rig_tool, const Eigen::Isometry3d& T_camera_rig,
                           const Eigen::Vector3d& eye, SceneGeometry& g) {
  // Worked out with the eye at the origin, then moved back.
  StaticVector<Eigen::Vector3d, kMaxToolMarkers> covered;
  const std::size_t n = marker_count(tool);
  for (std::size_t i = 0; i < n && i < kMaxToolMarkers; ++i)
    if ((o.covers >> i) & 1u) covered.push_back(T_rig_tool * marker_position(tool, i) - eye);
  if (covered.empty()) return;
  Eigen::Vector3d anchor = Eigen::Vector3d::Zero();
  for (const auto& m : covered) anchor += m;
  anchor /= static_cast<double>(covered.size());
  const double dist = anchor.norm();
  if (dist <= o.standoff + 1.0) return;
  const Eigen::Vector3d n_rig = -anchor / dist;  // faces the rig origin
  const double plane_d = n_rig.dot(anchor + o.standoff * n_rig);
  // Where the lines from the origin to the covered markers cross the occluder's plane.
  StaticVector<Eigen::Vector3d, kMaxToolMarkers> on_plane;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& m : covered) {
    on_plane.push_back(m * (plane_d / n_rig.dot(m)));
    centre += on_plane.back();
  }
  centre /= static_cast<double>(on_plane.size());
  Eigen::Vector3d ex = on_plane.back() - on_plane[0];
  double span = ex.norm();
  if (span < 1e-9) {
    ex = n_rig.unitOrthogonal();
    span = 0.0;
  } else {
    ex /= span;
  }
  PlaneItem p;
  p.kind = o.shape == OccluderShape::disc ? PlaneKind::disc : PlaneKind::bar;
  p.half_x = o.shape == OccluderShape::disc ? o.radius : 0.5 * span + o.radius + 0.5 * o.length;
  p.half_y = o.radius;
  p.origin = T_camera_rig * (centre + eye);
  p.ex = T_camera_rig.linear() * ex;
  p.normal = T_camera_rig.linear() * (-n_rig);
  p.ey = p.normal.cross(p.ex);
  p.occluder = index;
  p.tool = o.tool;
  g.planes.push_back(p);
}

// Every solid object in camera `camera`'s frame at time t of frame `frame` (occluders are
// switched by frame, so all sub-frame instants of one frame see the same objects).
inline void scene_geometry(const SceneConfig& cfg, const SceneLayout& layout, int camera, double t,
                           std::uint64_t frame, SceneGeometry& g) {
  g.clear();
  const Eigen::Isometry3d& T_camera_rig = cfg.rig[static_cast<std::size_t>(camera)].T_camera_rig();
  StaticVector<Eigen::Isometry3d, kMaxSceneTools> T_rig_tool;
  for (std::size_t k = 0; k < cfg.tools.size(); ++k) {
    const Tool& tool = cfg.tools[k];
    T_rig_tool.push_back(layout.trajectories[k].T_ref_tool(t));
    const Eigen::Isometry3d T_camera_tool = T_camera_rig * T_rig_tool.back();
    g.T_camera_tool.push_back(T_camera_tool);
    const int ki = static_cast<int>(k);
    if (tool.kind == MarkerKind::spheres) {
      for (std::size_t i = 0; i < tool.spheres.points.size(); ++i)
        g.spheres.push_back(
            {T_camera_tool * tool.spheres.points[i], tool.spheres.radius, ki, static_cast<int>(i)});
    } else {
      for (std::size_t m = 0; m < tool.aruco.size(); ++m) {
        const Eigen::Isometry3d T_camera_marker = T_camera_tool * tool.aruco[m].T_tool_marker;
        PlaneItem p;
        p.origin = T_camera_marker.translation();
        p.ex = T_camera_marker.linear().col(0);
        p.ey = T_camera_marker.linear().col(1);
        p.normal = T_camera_marker.linear().col(2);
        p.half_x = p.half_y = layout.aruco_half[k][m];
        p.kind = PlaneKind::aruco;
        p.tool = ki;
        p.marker = static_cast<int>(m);
        g.planes.push_back(p);
      }
    }
  }
  for (std::size_t i = 0; i < cfg.occluders.size(); ++i) {
    const Occluder& o = cfg.occluders[i];
    if (!o.frames.contains(frame)) continue;
    const auto k = static_cast<std::size_t>(o.tool);
    const Eigen::Vector3d eye = o.camera < 0 ? Eigen::Vector3d::Zero()
                                             : Eigen::Vector3d(cfg.rig[static_cast<std::size_t>(o.camera)]
                                                                   .T_camera_rig()
                                                                   .inverse()
                                                                   .translation());
    place_occluder(o, static_cast<int>(i), cfg.tools[k], T_rig_tool[k], T_camera_rig, eye, g);
  }
}

// Anything but the object itself on the ray s * d before s_own?
inline bool blocked(const SceneGeometry& g, const Eigen::Vector3d& d, double s_own, int self_sphere,
                    int self_plane) {
  const double limit = s_own * (1.0 - 1e-9);
  for (std::size_t i = 0; i < g.spheres.size(); ++i)
    if (static_cast<int>(i) != self_sphere && hit_sphere(d, g.spheres[i]) < limit) return true;
  for (std::size_t j = 0; j < g.planes.size(); ++j) {
    double u = 0.0, v = 0.0;
    if (static_cast<int>(j) != self_plane && hit_plane(d, g.planes[j], u, v) < limit) return true;
  }
  return false;
}

// Largest squared normalised radius in the image (with a margin): beyond it the lens model
// may fold back, so a projection there is not trusted to be in the image.
struct ViewLimits {
  double r2_max = 0.0;
};

inline ViewLimits view_limits(const CameraModel& camera) {
  ViewLimits lim;
  const double w = camera.width(), h = camera.height();
  constexpr int kSteps = 32;
  for (int i = 0; i <= kSteps; ++i) {
    const double a = static_cast<double>(i) / kSteps;
    for (const Eigen::Vector2d& px :
         {Eigen::Vector2d(-0.5, -0.5 + a * h), Eigen::Vector2d(w - 0.5, -0.5 + a * h),
          Eigen::Vector2d(-0.5 + a * w, -0.5), Eigen::Vector2d(-0.5 + a * w, h - 0.5)})
      lim.r2_max = std::max(lim.r2_max, camera.undistort(px).squaredNorm());
  }
  lim.r2_max *= 1.1;
  return lim;
}

inline bool in_view(const CameraModel& camera, const ViewLimits& lim, const Eigen::Vector3d& p) {
  if (p.z() <= 1e-9) return false;
  const Eigen::Vector2d n(p.x() / p.z(), p.y() / p.z());
  if (n.squaredNorm() > lim.r2_max) return false;
  return camera.in_image(camera.to_pixel(camera.distort(n)));
}

struct Seen {
  bool all = true;
  bool any = false;
  void add(bool ok) {
    all = all && ok;
    any = any || ok;
  }
};

// Samples the silhouette of sphere `index`: its rim (the limb circle), an inner ring and
// the centre; each must be in the image and not hidden by anything nearer.
inline Seen sphere_seen(const SceneGeometry& g, const CameraModel& camera, const ViewLimits& lim, int index) {
  const SphereItem& s = g.spheres[static_cast<std::size_t>(index)];
  const double dist = s.centre.norm();
  if (dist <= s.radius * (1.0 + 1e-6)) return {false, false};
  const Eigen::Vector3d axis = s.centre / dist;
  const Eigen::Vector3d e1 = axis.unitOrthogonal(), e2 = axis.cross(e1);
  const double r2 = s.radius * s.radius;
  const Eigen::Vector3d limb_centre = s.centre * (1.0 - r2 / (dist * dist));
  const double rho = s.radius * std::sqrt(dist * dist - r2) / dist * (1.0 - 1e-7);
  Seen seen;
  const auto test = [&](const Eigen::Vector3d& q) {
    double s_own = hit_sphere(q, s);
    if (s_own == kNoHit) s_own = 1.0;  // grazing the rim
    seen.add(in_view(camera, lim, s_own * q) && !blocked(g, q, s_own, index, -1));
  };
  constexpr int kRim = 48, kInner = 8;
  for (int i = 0; i < kRim; ++i) {
    const double a = 2.0 * std::numbers::pi * i / kRim;
    test(limb_centre + rho * (std::cos(a) * e1 + std::sin(a) * e2));
  }
  for (int i = 0; i < kInner; ++i) {
    const double a = 2.0 * std::numbers::pi * i / kInner;
    test(limb_centre + 0.5 * rho * (std::cos(a) * e1 + std::sin(a) * e2));
  }
  test(limb_centre);
  return seen;
}

// Samples the black square of ArUco plane `index` (border and interior); a marker seen
// from behind is not seen.
inline Seen aruco_seen(const SceneGeometry& g, const CameraModel& camera, const ViewLimits& lim, int index,
                       double black_half) {
  const PlaneItem& p = g.planes[static_cast<std::size_t>(index)];
  if (p.normal.dot(p.origin) >= 0.0) return {false, false};
  Seen seen;
  const auto test = [&](double u, double v) {
    const Eigen::Vector3d q = p.origin + u * p.ex + v * p.ey;
    seen.add(in_view(camera, lim, q) && !blocked(g, q, 1.0, -1, index));
  };
  const double b = black_half;
  constexpr int kEdge = 8;
  for (int i = 0; i < kEdge; ++i) {
    const double a = -b + 2.0 * b * i / kEdge;
    test(a, -b);
    test(b, a);
    test(-a, b);
    test(-b, -a);
  }
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) test(0.8 * b * (i - 2) / 2.0, 0.8 * b * (j - 2) / 2.0);
  return seen;
}

inline FrameTruth frame_truth(const SceneConfig& cfg, const SceneGeometry& g, const CameraModel& camera,
                              const ViewLimits& lim, std::uint64_t frame, int camera_id) {
  FrameTruth truth;
  truth.timestamp = cfg.timestamp(frame);
  truth.sequence = frame;
  truth.camera_id = camera_id;
  for (std::size_t k = 0; k < cfg.tools.size(); ++k) {
    const Tool& tool = cfg.tools[k];
    ToolTruth t;
    t.T_camera_tool = g.T_camera_tool[k];
    t.tip_camera = t.T_camera_tool * tool.tip;
    t.marker_count = static_cast<int>(marker_count(tool));
    t.box = tool_box(camera, tool, t.T_camera_tool);
    truth.tools.push_back(t);
  }
  const auto mark = [&](int tool, int marker, Seen seen) {
    ToolTruth& t = truth.tools[static_cast<std::size_t>(tool)];
    if (seen.all && seen.any) t.visible_mask |= 1u << marker;
    if (seen.any) t.partly_visible_mask |= 1u << marker;
  };
  for (std::size_t i = 0; i < g.spheres.size(); ++i)
    mark(g.spheres[i].tool, g.spheres[i].marker, sphere_seen(g, camera, lim, static_cast<int>(i)));
  for (std::size_t j = 0; j < g.planes.size(); ++j) {
    const PlaneItem& p = g.planes[j];
    if (p.kind != PlaneKind::aruco) continue;
    const double black_half =
        0.5 * cfg.tools[static_cast<std::size_t>(p.tool)].aruco[static_cast<std::size_t>(p.marker)].size;
    mark(p.tool, p.marker, aruco_seen(g, camera, lim, static_cast<int>(j), black_half));
  }
  for (ToolTruth& t : truth.tools) {
    const std::uint32_t all = t.marker_count >= 32 ? 0xffffffffu : (1u << t.marker_count) - 1u;
    t.fully_visible = t.marker_count > 0 && t.visible_mask == all;
  }
  return truth;
}

// (b, e) frames -> seconds, so that frames b .. e-1 are the ones inside the span.
inline TimeSpan frame_span(const FrameRange& r, double fps, double end_shift) {
  return {static_cast<double>(r.begin) / fps, (static_cast<double>(r.end) - end_shift) / fps};
}

}  // namespace detail

inline void SceneConfig::validate() const {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("otrack::SceneConfig: " + what);
  };
  if (rig.empty()) fail("the rig has no camera");
  for (std::size_t c = 0; c < rig.size(); ++c)
    if (rig[c].width() < 2 || rig[c].height() < 2) fail("camera " + std::to_string(c) + " has no image size");
  if (tools.size() > detail::kMaxSceneTools) fail("at most 4 tools, got " + std::to_string(tools.size()));
  if (!(fps > 0.0)) fail("fps must be positive");
  if (imu.rate_hz != 0.0 && !(imu.rate_hz >= 10.0 && imu.rate_hz <= 10000.0))
    fail("imu.rate_hz must be 0 (no IMU) or 10..10000, got " + std::to_string(imu.rate_hz));
  if (motion_blur.enabled && (motion_blur.samples < 1 || motion_blur.samples > 8))
    fail("motion_blur.samples must be 1..8");
  std::size_t planes = occluders.size();
  for (const Tool& t : tools) {
    const std::size_t n = detail::marker_count(t);
    if (n > detail::kMaxToolMarkers) fail("tool '" + t.name + "' has more than 32 markers");
    if (t.kind == MarkerKind::spheres && !(t.spheres.radius > 0.0))
      fail("tool '" + t.name + "' has no sphere radius");
    if (t.kind == MarkerKind::spheres && !t.spheres.colors.empty() && t.spheres.colors.size() != t.spheres.points.size())
      fail("tool '" + t.name + "' has " + std::to_string(t.spheres.colors.size()) + " sphere colours for " +
           std::to_string(t.spheres.points.size()) + " spheres");
    if (t.kind == MarkerKind::aruco) {
      for (const ArucoMarker& m : t.aruco) {
        (void)aruco_dictionary_id(m.dictionary);
        if (!(m.size > 0.0)) fail("tool '" + t.name + "' has an ArUco marker of no size");
      }
      planes += n;
    }
  }
  if (planes > detail::kMaxScenePlanes) fail("too many ArUco markers and occluders (at most 64)");
  for (const Occluder& o : occluders)
    if (o.tool < 0 || static_cast<std::size_t>(o.tool) >= tools.size())
      fail("an occluder names a tool that is not there");
  for (const Occluder& o : occluders)
    if (o.camera < -1 || o.camera >= static_cast<int>(rig.size())) fail("an occluder names a camera that is not in the rig");
}

inline Trajectory SceneConfig::trajectory(std::size_t tool) const {
  TrajectoryConfig tc = motion;
  if (tc.view.half_tan_x <= 0.0 || tc.view.half_tan_y <= 0.0) tc.view = view_cone(rig.at(0));
  for (const FrameRange& r : still) tc.still.push_back(detail::frame_span(r, fps, 1.0));
  for (const FrameRange& r : leave_view) tc.leave_view.push_back(detail::frame_span(r, fps, 0.5));
  const Tool& t = tools.at(tool);
  std::vector<double> halves;
  for (const ArucoMarker& m : t.aruco) halves.push_back(detail::aruco_half_extent(m, aruco_quiet_zone));
  const auto [centre, radius] = detail::tool_extent(t, halves);
  return Trajectory(std::move(tc), centre, radius, static_cast<int>(tool));
}

inline FrameTruth SceneConfig::truth(std::uint64_t frame, int camera) const {
  const detail::SceneLayout layout = detail::scene_layout(*this);
  const CameraModel& cam = rig.at(static_cast<std::size_t>(camera));
  detail::SceneGeometry g;
  detail::scene_geometry(*this, layout, camera, timestamp(frame), frame, g);
  return detail::frame_truth(*this, g, cam, detail::view_limits(cam), frame, camera);
}

// Every frame's truth of a synthetic scene, worked out once up front, so that scoring a run
// costs a table look-up per frame. (The same truth that SyntheticSource::truth() reports.)
inline std::vector<FrameTruth> scene_truths(const SceneConfig& scene, int camera = 0) {
  std::vector<FrameTruth> truths;
  truths.reserve(scene.frame_count);
  for (std::uint64_t f = 0; f < scene.frame_count; ++f) truths.push_back(scene.truth(f, camera));
  return truths;
}

// The truth of a rig's poses (the reference camera 0's frame), where a marker counts as
// seen when at least `min_cameras` cameras see it whole: a rig's "fully visible" frame is
// one in which every marker can be triangulated. Partly seen: by any camera.
inline std::vector<FrameTruth> rig_truths(const SceneConfig& scene, int min_cameras = 2) {
  std::vector<FrameTruth> truths;
  truths.reserve(scene.frame_count);
  for (std::uint64_t f = 0; f < scene.frame_count; ++f) {
    FrameTruth t = scene.truth(f, 0);
    for (std::size_t k = 0; k < t.tools.size(); ++k) {
      std::array<int, detail::kMaxToolMarkers> seen{};
      std::uint32_t partly = 0;
      for (std::size_t c = 0; c < scene.rig.size(); ++c) {
        const ToolTruth tc = scene.truth(f, static_cast<int>(c)).tools[k];
        partly |= tc.visible_mask | tc.partly_visible_mask;
        for (int i = 0; i < tc.marker_count; ++i) seen[static_cast<std::size_t>(i)] += (tc.visible_mask >> i) & 1u;
      }
      ToolTruth& tt = t.tools[k];
      tt.visible_mask = 0;
      for (int i = 0; i < tt.marker_count; ++i)
        if (seen[static_cast<std::size_t>(i)] >= min_cameras) tt.visible_mask |= 1u << i;
      tt.partly_visible_mask = partly;
      tt.fully_visible = tt.marker_count > 0 && tt.visible_mask == (1u << tt.marker_count) - 1u;
    }
    truths.push_back(t);
  }
  return truths;
}

}  // namespace otrack
