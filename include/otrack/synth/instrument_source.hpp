#pragma once
// Rendered frames of an instrument without markers (synth/instrument.hpp), with exact ground
// truth: a shaded, textured mesh that moves along the scenes' trajectory (synth/trajectory.hpp)
// over a textured background, with motion blur, sensor noise and occluders held in front
// of it. The edge trackers are measured on these frames.
//
// Shading: a ring light at the lens (Lambert with the view ray), a smooth normal on the
// round shaft (its facets do not show), and a fine value-noise texture fixed to the
// surface, so that features on it move with the tool, as KLT needs.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <otrack/core/box.hpp>
#include <otrack/core/camera.hpp>
#include <otrack/core/concepts.hpp>
#include <otrack/core/frame.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/core/truth.hpp>
#include <otrack/io/camera_yaml.hpp>
#include <otrack/io/errors.hpp>
#include <otrack/io/tool_yaml.hpp>
#include <otrack/io/tum_writer.hpp>
#include <otrack/synth/detail/aruco_texture.hpp>
#include <otrack/synth/detail/background.hpp>
#include <otrack/synth/instrument.hpp>
#include <otrack/synth/mesh_raster.hpp>
#include <otrack/synth/render_frames.hpp>
#include <otrack/synth/scene.hpp>
#include <otrack/synth/trajectory.hpp>

namespace otrack {

// A flat grey disc held in front of a point of the instrument (tool frame) while `frames`
// last, on the line from the camera to that point: it hides the same part as the tool moves.
struct InstrumentOccluder {
  FrameRange frames;
  Eigen::Vector3d anchor_tool{-40.0, 0.0, 0.0};
  double radius = 25.0;     // mm
  double standoff = 60.0;   // toward the camera, mm
  std::array<std::uint8_t, 3> bgr{105, 110, 115};
};

struct InstrumentScene {
  CameraModel camera{1280, 720, 900.0, 900.0, 639.5, 359.5};
  InstrumentShape shape;
  std::string tool_name = "grasper";
  std::uint64_t frame_count = 150;
  double fps = 30.0;
  std::uint64_t seed = 5;
  double noise_sigma = 2.0;  // grey levels, per channel
  MotionBlur motion_blur{true, 4, 0.5};
  TrajectoryConfig motion{};
  std::vector<InstrumentOccluder> occluders;
  // A printed marker on the handle (instrument_handle_marker): the tool then carries it, and
  // its file lists it beside the edge model.
  std::optional<ArucoMarker> marker;
  Background background;
  // The background's brightness: below 1, a darker field (tissue in shadow) than the
  // sphere scenes' mid grey, so that the instrument's outline is a clear step.
  double background_gain = 0.7;
  int supersample = 3;  // rays per pixel side

  [[nodiscard]] Tool tool() const {
    Tool t = instrument_tool(shape, tool_name);
    if (marker) {
      t.kind = MarkerKind::aruco;
      t.aruco = {*marker};
    }
    return t;
  }
  [[nodiscard]] Trajectory trajectory() const {
    TrajectoryConfig tc = motion;
    if (tc.view.half_tan_x <= 0.0 || tc.view.half_tan_y <= 0.0) tc.view = view_cone(camera);
    const InstrumentMesh mesh = instrument_mesh(shape);
    Eigen::Vector3d lo = mesh.model.vertices[0], hi = lo;
    for (const Eigen::Vector3d& v : mesh.model.vertices) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    const Eigen::Vector3d centre = 0.5 * (lo + hi);
    double radius = 0.0;
    for (const Eigen::Vector3d& v : mesh.model.vertices) radius = std::max(radius, (v - centre).norm());
    return Trajectory(std::move(tc), centre, radius, 0);
  }
  [[nodiscard]] double timestamp(std::uint64_t frame) const { return static_cast<double>(frame) / fps; }
};

namespace detail {

// Smooth value noise in [0, 1] on a 3D lattice (cell in mm), two octaves.
inline float surface_texture(const Eigen::Vector3d& p, double cell, std::uint64_t seed) {
  // A lattice value per integer corner: a hash of seed, x, y and z (their products are
  // xor-ed, so each axis' term is taken once per octave for its two corners).
  const std::uint64_t s = seed * 0x9E3779B97F4A7C15ull;
  const auto mix = [](std::uint64_t h) {
    h ^= h >> 31;
    h *= 0xD6E8FEB86659FD93ull;
    h ^= h >> 32;
    return static_cast<float>(h & 0xffffff) / static_cast<float>(0xffffff);
  };
  // floor() for the lattice coordinates (well inside a long's range), without a libm call.
  const auto floor_long = [](double x) {
    const long i = static_cast<long>(x);
    return static_cast<double>(i) > x ? i - 1 : i;
  };
  float out = 0.0f, amp = 0.65f;
  for (int octave = 0; octave < 2; ++octave) {
    const Eigen::Vector3d q = p / (cell / (1 << octave));
    const long ix = floor_long(q.x()), iy = floor_long(q.y()), iz = floor_long(q.z());
    const auto smooth = [](double f) { return static_cast<float>(f * f * (3.0 - 2.0 * f)); };
    const float fx = smooth(q.x() - static_cast<double>(ix)), fy = smooth(q.y() - static_cast<double>(iy)),
                fz = smooth(q.z() - static_cast<double>(iz));
    const std::uint64_t hx[2] = {static_cast<std::uint64_t>(ix) * 0xBF58476D1CE4E5B9ull,
                                 static_cast<std::uint64_t>(ix + 1) * 0xBF58476D1CE4E5B9ull};
    const std::uint64_t hy[2] = {static_cast<std::uint64_t>(iy) * 0x94D049BB133111EBull,
                                 static_cast<std::uint64_t>(iy + 1) * 0x94D049BB133111EBull};
    const std::uint64_t hz[2] = {static_cast<std::uint64_t>(iz) * 0x2545F4914F6CDD1Dull,
                                 static_cast<std::uint64_t>(iz + 1) * 0x2545F4914F6CDD1Dull};
    float v = 0.0f;
    for (int c = 0; c < 8; ++c) {
      const float w = ((c & 1) ? fx : 1 - fx) * ((c & 2) ? fy : 1 - fy) * ((c & 4) ? fz : 1 - fz);
      v += w * mix(s ^ hx[c & 1] ^ hy[(c >> 1) & 1] ^ hz[(c >> 2) & 1]);
    }
    out += amp * v;
    amp = 0.35f;
  }
  return out;
}

}  // namespace detail

class InstrumentSource {
 public:
  explicit InstrumentSource(InstrumentScene scene)
      : scene_(std::move(scene)), mesh_(instrument_mesh(scene_.shape)), trajectory_(scene_.trajectory()) {
    for (std::size_t f = 0; f < mesh_.model.triangles.size(); ++f) normals_.push_back(mesh_.model.normal(static_cast<int>(f)));
    if (scene_.camera.width() < 2 || scene_.camera.height() < 2)
      throw std::invalid_argument("otrack::InstrumentSource: the camera has no image size");
    if (!(scene_.fps > 0.0)) throw std::invalid_argument("otrack::InstrumentSource: fps must be positive");
    if (scene_.motion_blur.enabled && (scene_.motion_blur.samples < 1 || scene_.motion_blur.samples > 8))
      throw std::invalid_argument("otrack::InstrumentSource: motion_blur.samples must be 1..8");
    const int w = scene_.camera.width(), h = scene_.camera.height();
    const cv::Mat bg = scene_.background.image_path.empty() ? detail::textured_background(w, h, scene_.seed)
                                                            : detail::load_background(scene_.background.image_path, w, h);
    bg.convertTo(background_, CV_32FC3, scene_.background_gain);
    tool_ = scene_.tool();
    if (scene_.marker) {
      marker_texture_ = detail::make_aruco_texture(*scene_.marker, 1.0);
      T_marker_tool_ = scene_.marker->T_tool_marker.inverse();
    }
  }

  std::optional<Frame<Bgr8>> next() {
    if (next_frame_ >= scene_.frame_count) return std::nullopt;
    return render(next_frame_++);
  }

  Frame<Bgr8> render(std::uint64_t frame) {
    const int K = scene_.motion_blur.enabled ? scene_.motion_blur.samples : 1;
    const double t = scene_.timestamp(frame);
    accum_.create(background_.size(), CV_32FC3);
    accum_.setTo(cv::Scalar::all(0.0));
    for (int k = 0; k < K; ++k) {
      const double tk =
          K == 1 ? t : t + scene_.motion_blur.exposure / scene_.fps * ((k + 0.5) / K - 0.5);
      draw(trajectory_.T_ref_tool(tk), frame, 1.0f / static_cast<float>(K));
    }
    if (scene_.noise_sigma > 0.0) {
      noise_.create(accum_.size(), CV_32FC3);
      cv::RNG rng(scene_.seed * 7919u + frame * 104729u + 1u);
      rng.fill(noise_, cv::RNG::NORMAL, cv::Scalar::all(0.0), cv::Scalar::all(scene_.noise_sigma));
      accum_ += noise_;
    }
    accum_.convertTo(image_, CV_8UC3);
    truth_ = truth(frame);
    Frame<Bgr8> out;
    out.image = ImageView<Bgr8>::from(image_);
    out.stamp.timestamp = t;
    out.stamp.sequence = frame;
    out.stamp.arrival = std::chrono::steady_clock::now();
    return out;
  }

  // The truth of any frame: the pose at mid-exposure, the tip, the image box of the mesh;
  // fully_visible when the mesh is inside the image and no occluder is up.
  [[nodiscard]] FrameTruth truth(std::uint64_t frame) const {
    FrameTruth truth;
    truth.timestamp = scene_.timestamp(frame);
    truth.sequence = frame;
    ToolTruth tt;
    tt.T_camera_tool = trajectory_.T_ref_tool(truth.timestamp);
    tt.tip_camera = tt.T_camera_tool * tool_.tip;
    double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
    bool inside = true;
    for (const Eigen::Vector3d& v : mesh_.model.vertices) {
      const Eigen::Vector3d p = tt.T_camera_tool * v;
      if (p.z() <= 1.0) {
        inside = false;
        continue;
      }
      const Eigen::Vector2d q = scene_.camera.project(p);
      inside = inside && scene_.camera.in_image(q);
      x0 = std::min(x0, q.x());
      y0 = std::min(y0, q.y());
      x1 = std::max(x1, q.x());
      y1 = std::max(y1, q.y());
    }
    const double w = scene_.camera.width(), h = scene_.camera.height();
    x0 = std::max(x0, -0.5);
    y0 = std::max(y0, -0.5);
    x1 = std::min(x1, w - 0.5);
    y1 = std::min(y1, h - 0.5);
    if (x1 > x0 && y1 > y0) tt.box = Box{x0, y0, x1 - x0, y1 - y0};
    bool occluded = false;
    for (const InstrumentOccluder& o : scene_.occluders) occluded = occluded || o.frames.contains(frame);
    tt.fully_visible = inside && !occluded;
    truth.tools.push_back(tt);
    return truth;
  }

  [[nodiscard]] const FrameTruth& truth() const { return truth_; }
  [[nodiscard]] const InstrumentScene& scene() const { return scene_; }
  [[nodiscard]] const CameraModel& camera() const { return scene_.camera; }
  [[nodiscard]] const Tool& tool() const { return tool_; }
  [[nodiscard]] std::uint64_t frame_count() const { return scene_.frame_count; }
  void seek(std::uint64_t frame) { next_frame_ = frame; }

 private:
  void draw(const Eigen::Isometry3d& T, std::uint64_t frame, float weight) {
    triangles_.clear();
    const EdgeModel& m = mesh_.model;
    for (std::size_t f = 0; f < m.triangles.size(); ++f) {
      const auto& tri = m.triangles[f];
      triangles_.push_back({T * m.vertices[static_cast<std::size_t>(tri[0])], T * m.vertices[static_cast<std::size_t>(tri[1])],
                            T * m.vertices[static_cast<std::size_t>(tri[2])], static_cast<int>(f)});
    }
    const int tool_triangles = static_cast<int>(triangles_.size());
    for (const InstrumentOccluder& o : scene_.occluders) {
      if (!o.frames.contains(frame)) continue;
      const Eigen::Vector3d anchor = T * o.anchor_tool;
      const Eigen::Vector3d axis = anchor.normalized();
      const Eigen::Vector3d c = anchor - o.standoff * axis;
      const Eigen::Vector3d e1 = axis.unitOrthogonal(), e2 = axis.cross(e1);
      constexpr int kSides = 32;
      for (int i = 0; i < kSides; ++i) {
        const double a0 = 2.0 * std::numbers::pi * i / kSides, a1 = 2.0 * std::numbers::pi * (i + 1) / kSides;
        triangles_.push_back({c, c + o.radius * (std::cos(a0) * e1 + std::sin(a0) * e2),
                              c + o.radius * (std::cos(a1) * e1 + std::sin(a1) * e2),
                              -1 - static_cast<int>(&o - scene_.occluders.data())});
      }
    }
    const Eigen::Isometry3d T_inv = T.inverse();
    const Eigen::Matrix3d& R = T.linear();
    const auto shade = [&](const RasterHit& h) -> Eigen::Vector3f {
      const RasterTriangle& tri = triangles_[static_cast<std::size_t>(h.triangle)];
      if (h.triangle >= tool_triangles) {
        const auto& c = scene_.occluders[static_cast<std::size_t>(-1 - tri.id)].bgr;
        return {static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2])};
      }
      const InstrumentPart part = mesh_.part[static_cast<std::size_t>(tri.id)];
      const Eigen::Vector3d p_tool = T_inv * h.point;
      Eigen::Vector3d n_tool = part == InstrumentPart::shaft ? Eigen::Vector3d(0.0, p_tool.y(), p_tool.z()).normalized()
                                                             : normals_[static_cast<std::size_t>(tri.id)];
      const double lambert = std::abs((R * n_tool).dot(-h.point.normalized()));
      Eigen::Vector3f albedo = Eigen::Vector3f::Zero();
      double cell = 1.2;
      switch (part) {
        case InstrumentPart::shaft: albedo = {178.0f, 176.0f, 170.0f}; break;
        case InstrumentPart::cap: albedo = {150.0f, 150.0f, 150.0f}; break;
        case InstrumentPart::handle: albedo = {165.0f, 125.0f, 85.0f}; cell = 2.0; break;
        case InstrumentPart::jaw: albedo = {205.0f, 205.0f, 200.0f}; cell = 0.9; break;
      }
      if (part == InstrumentPart::handle && scene_.marker) {  // the printed marker: matte paper, no texture
        const Eigen::Vector3d q = T_marker_tool_ * p_tool;
        if (std::abs(q.z()) < 1e-3 && std::abs(q.x()) <= marker_texture_.half && std::abs(q.y()) <= marker_texture_.half) {
          const float grey = static_cast<float>(25.0 + 200.0 * marker_texture_.sample(q.x(), q.y()));
          return Eigen::Vector3f::Constant(grey * static_cast<float>(0.72 + 0.28 * lambert));
        }
      }
      const float tex = 0.7f + 0.6f * detail::surface_texture(p_tool, cell, 17);
      // Diffuse theatre light besides the ring light: the shading falls off gently toward a
      // round part's outline, so the outline, not the shading, is the strongest step.
      const float light = static_cast<float>(0.72 + 0.28 * lambert);
      return albedo * (tex * light);
    };
    raster_triangles(accum_, background_, scene_.camera, triangles_, scene_.supersample, weight, scratch_, shade);
  }

  InstrumentScene scene_;
  InstrumentMesh mesh_;
  Trajectory trajectory_;
  Tool tool_;
  cv::Mat background_, accum_, noise_, image_;
  std::vector<Eigen::Vector3d> normals_;  // the mesh's faces', tool frame
  std::vector<RasterTriangle> triangles_;
  RasterScratch scratch_;
  detail::ArucoTexture marker_texture_;
  Eigen::Isometry3d T_marker_tool_ = Eigen::Isometry3d::Identity();
  FrameTruth truth_;
  std::uint64_t next_frame_ = 0;
};

static_assert(Source<InstrumentSource>);

// The instrument scenes by name (otrack-make-scene --preset):
//   instrument           150 frames at 30 fps, brisk motion with motion blur;
//   instrument_occluded  the same, with a disc held over the middle of the shaft (frames
//                        40-59) and one that hides the whole instrument (frames 95-104);
//   instrument_aruco     the same motion, with a printed ArUco marker on the handle's top
//                        (DICT_4X4_50 id 7, 18 mm) and a disc that hides it in frames 60-84.
inline std::vector<std::string_view> instrument_preset_names() {
  return {"instrument", "instrument_occluded", "instrument_aruco"};
}

inline InstrumentScene instrument_preset(std::string_view name) {
  InstrumentScene s;
  s.motion.z_min = 280.0;
  s.motion.z_max = 450.0;
  s.motion.time_scale = 1.5;
  if (name == "instrument") return s;
  if (name == "instrument_occluded") {
    s.occluders.push_back({{40, 60}, {-65.0, 0.0, 0.0}, 30.0, 60.0});
    s.occluders.push_back({{95, 105}, {-70.0, 0.0, 0.0}, 170.0, 50.0});
    return s;
  }
  if (name == "instrument_aruco") {
    s.marker = instrument_handle_marker(s.shape);
    const Eigen::Vector3d handle_top = s.marker->T_tool_marker.translation();
    s.occluders.push_back({{60, 85}, handle_top, 16.0, 40.0});  // the marker hidden, the rest of the tool not
    return s;
  }
  throw std::invalid_argument("otrack::instrument_preset: unknown scene '" + std::string(name) +
                              "'; expected instrument, instrument_occluded or instrument_aruco");
}

// The instrument's mesh as Wavefront OBJ text (vertices and triangles, 1-based), for the
// tool file's `model: {mesh: ...}` and any mesh viewer.
inline std::string instrument_obj(const InstrumentShape& shape) {
  const InstrumentMesh mesh = instrument_mesh(shape);
  std::string out = "# otrack instrument (mm, tool frame)\n";
  char line[128];
  for (const Eigen::Vector3d& v : mesh.model.vertices) {
    std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", v.x(), v.y(), v.z());
    out += line;
  }
  for (const auto& t : mesh.model.triangles) {
    std::snprintf(line, sizeof line, "f %d %d %d\n", t[0] + 1, t[1] + 1, t[2] + 1);
    out += line;
  }
  return out;
}

// The scene as a recording (formats.md, "Recorded input"): camera.yaml, tool.yaml (its model
// in instrument.obj beside it), model.cao (the same shape for ViSP), frames/frame_%05d.png,
// groundtruth.tum, boxes.csv and visibility.csv (fully_visible per frame). Throws FileError.
inline void write_instrument_scene(const InstrumentScene& scene, const std::filesystem::path& dir,
                                   std::uint64_t max_frames = 0) {
  namespace fs = std::filesystem;
  fs::create_directories(dir / "frames");
  save_camera(dir / "camera.yaml", scene.camera);
  const auto write_text = [&](const fs::path& path, const std::string& text) {
    std::ofstream out(path);
    if (!out || !(out << text) || !out.flush()) throw FileError(path, "cannot write");
  };
  write_text(dir / "instrument.obj", instrument_obj(scene.shape));
  write_text(dir / "model.cao", instrument_cao(scene.shape));
  Tool tool = scene.tool();
  tool.model.mesh_path = "instrument.obj";
  save_tool(dir / "tool.yaml", tool);
  TumWriter truth_file(dir / "groundtruth.tum");
  std::ofstream boxes(dir / "boxes.csv"), vis(dir / "visibility.csv");
  if (!boxes) throw FileError(dir / "boxes.csv", "cannot open for writing");
  if (!vis) throw FileError(dir / "visibility.csv", "cannot open for writing");
  boxes << "image,x,y,w,h\n";
  vis << "frame,timestamp,camera,tool,fully_visible,visible_mask,partly_visible_mask\n";
  const std::uint64_t frames = max_frames ? std::min(max_frames, scene.frame_count) : scene.frame_count;
  const std::vector<FrameTruth> truths = render_frames(
      frames, [&] { return InstrumentSource(scene); },
      [&](std::uint64_t i, const cv::Mat& image) {
        const fs::path file = dir / "frames" / detail::frame_file_name(i);
        if (!cv::imwrite(file.string(), image)) throw FileError(file, "cannot write the frame");
      });
  for (const FrameTruth& truth : truths) {
    const ToolTruth& t = truth.tools[0];
    Stamp stamp;
    stamp.timestamp = truth.timestamp;
    stamp.sequence = truth.sequence;
    truth_file.consume(ToolPose::tracked_pose(stamp, t.T_camera_tool, tool.tip, 0));
    if (t.box) {
      char row[128];
      std::snprintf(row, sizeof row, "frames/%s,%.2f,%.2f,%.2f,%.2f\n", detail::frame_file_name(truth.sequence).c_str(), t.box->x, t.box->y,
                    t.box->w, t.box->h);
      boxes << row;
    }
    vis << truth.sequence << ',' << std::to_string(truth.timestamp) << ",0,0," << (t.fully_visible ? 1 : 0) << ",0,0\n";
  }
  truth_file.close();
  if (!boxes.flush()) throw FileError(dir / "boxes.csv", "write error");
  if (!vis.flush()) throw FileError(dir / "visibility.csv", "write error");
}

}  // namespace otrack
