#pragma once
// Rendered views of a ChArUco board through a synthetic scene's cameras, so that a
// synthetic rig is calibrated the way a real one is (otrack-calibrate --rig on images),
// and tracking can be scored with the calibrated cameras instead of the true ones.
//
// The board is OpenCV's own drawing (cv::aruco::CharucoBoard::draw), printed on white paper
// with a one-square margin, and traced through each camera's lens by its ray map: every
// pixel is the mean of supersample x supersample rays, each meeting the board plane, so the
// corners are where the lens model puts them, to far below a tenth of a pixel.

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <otrack/calib/board.hpp>
#include <otrack/core/camera.hpp>
#include <otrack/io/aruco_dictionary.hpp>
#include <otrack/io/errors.hpp>
#include <otrack/synth/detail/background.hpp>
#include <otrack/synth/detail/random.hpp>
#include <otrack/synth/detail/ray_map.hpp>
#include <otrack/synth/scene.hpp>
#include <otrack/synth/trajectory.hpp>

namespace otrack {

struct BoardViewsOptions {
  CharucoBoard board{8, 6, 25.0, 18.0, "DICT_4X4_50"};  // 200 x 150 mm
  std::size_t shots = 30;
  std::uint64_t seed = 5;
  int supersample = 2;  // rays per pixel along each axis
  double max_tilt_deg = 30.0;  // about each of the board's axes (past ~60 deg from a camera, corners degrade)
};

// Where the board is held for each shot, T_rig_board: its centre spread over the scene's
// working volume (the z range and view cone its tools move in), facing the cameras, tilted
// about both axes up to max_tilt_deg and turned in its plane, as a person waves a board in
// front of a rig.
inline std::vector<Eigen::Isometry3d> board_shots(const SceneConfig& scene, const BoardViewsOptions& options) {
  check_board(options.board);
  const TrajectoryConfig& m = scene.motion;
  ViewCone view = m.view;
  if (view.half_tan_x <= 0.0 || view.half_tan_y <= 0.0) view = view_cone(scene.rig.at(0));
  const CharucoBoard& b = options.board;
  const Eigen::Vector3d board_centre(0.5 * b.squares_x * b.square_mm, 0.5 * b.squares_y * b.square_mm, 0.0);
  detail::Rng rng(options.seed);
  std::vector<Eigen::Isometry3d> shots;
  for (std::size_t s = 0; s < options.shots; ++s) {
    const double z = rng.uniform(m.z_min, m.z_max);
    const Eigen::Vector3d centre(rng.uniform(-1.0, 1.0) * view.half_tan_x * z * 0.5,
                                 rng.uniform(-1.0, 1.0) * view.half_tan_y * z * 0.5, z);
    // Board z (into the board) along the rig's +z: the printed side faces the cameras.
    const double tilt = options.max_tilt_deg * std::numbers::pi / 180.0;
    const Eigen::Matrix3d R = (Eigen::AngleAxisd(rng.uniform(-1.0, 1.0) * tilt, Eigen::Vector3d::UnitX()) *
                               Eigen::AngleAxisd(rng.uniform(-1.0, 1.0) * tilt, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(rng.uniform(-1.0, 1.0) * std::numbers::pi / 6.0, Eigen::Vector3d::UnitZ()))
                                  .toRotationMatrix();
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = centre - R * board_centre;
    shots.push_back(T);
  }
  return shots;
}

// One camera's view of the board, 8-bit grey: the board where it is seen (front side
// only), the camera's textured background elsewhere, Gaussian noise on top.
class BoardRenderer {
 public:
  BoardRenderer(const CameraModel& camera, const CharucoBoard& board, std::uint64_t background_seed)
      : rays_(camera), board_(board) {
    check_board(board);
    const auto dict = cv::aruco::getPredefinedDictionary(aruco_dictionary_id(board.dictionary));
    const auto cv_board = cv::aruco::CharucoBoard::create(board.squares_x, board.squares_y, static_cast<float>(board.square_mm),
                                                          static_cast<float>(board.marker_mm), dict);
    cv::Mat printed;
    cv_board->draw(cv::Size(board.squares_x * kTexelsPerSquare, board.squares_y * kTexelsPerSquare), printed, 0, 1);
    cv::copyMakeBorder(printed, paper_, kTexelsPerSquare, kTexelsPerSquare, kTexelsPerSquare, kTexelsPerSquare,
                       cv::BORDER_CONSTANT, cv::Scalar(255));
    paper_.convertTo(paper_, CV_32F, (kWhite - kBlack) / 255.0, kBlack);
    ones_ = cv::Mat::ones(paper_.size(), CV_32F);
    cv::cvtColor(detail::textured_background(camera.width(), camera.height(), background_seed), background_,
                 cv::COLOR_BGR2GRAY);
  }

  // Not const: the working buffers (tens of MB at 720p) are kept from one view to the next.
  [[nodiscard]] cv::Mat render(const Eigen::Isometry3d& T_camera_board, double noise_sigma, std::uint64_t noise_seed,
                               int supersample = 2) {
    cv::Mat& image = work_.image;
    background_.convertTo(image, CV_32F);
    if (front_and_whole(T_camera_board)) {
      const Eigen::Matrix3d H = texel_from_ray(T_camera_board);
      const cv::Rect box = paper_box(H);
      if (box.area() > 0) draw_paper(image, box, H, std::max(1, supersample));
    }
    if (noise_sigma > 0.0) {
      const std::vector<std::int8_t> noise = detail::noise_field(image.total(), noise_sigma, noise_seed);
      for (int y = 0; y < image.rows; ++y) {
        float* row = image.ptr<float>(y);
        const std::int8_t* n = noise.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(image.cols);
        for (int x = 0; x < image.cols; ++x) row[x] += n[x];
      }
    }
    cv::Mat out;
    image.convertTo(out, CV_8U);  // rounds and saturates
    return out;
  }

 private:
  static constexpr int kTexelsPerSquare = 200;  // 0.125 mm texels on a 25 mm square: finer than any ray
  static constexpr double kBlack = 35.0, kWhite = 215.0;

  // The printed side faces the camera, and the whole sheet is in front of it (so no ray
  // meets the sheet behind the camera, and the homography below is all it takes).
  [[nodiscard]] bool front_and_whole(const Eigen::Isometry3d& T_camera_board) const {
    if (T_camera_board.inverse().translation().z() >= 0.0) return false;
    const double per_mm = kTexelsPerSquare / board_.square_mm;
    for (const double u : {-0.5, paper_.cols - 0.5})
      for (const double v : {-0.5, paper_.rows - 0.5}) {
        const Eigen::Vector3d corner((u + 0.5) / per_mm - board_.square_mm, (v + 0.5) / per_mm - board_.square_mm, 0.0);
        if ((T_camera_board * corner).z() <= 0.0) return false;
      }
    return true;
  }

  // Paper texel coordinates (pixel centres at integers) of the point where the ray (x, y, 1)
  // meets the board plane: a homography of the ray, texel ~ A [r1 r2 t]^-1 ray.
  [[nodiscard]] Eigen::Matrix3d texel_from_ray(const Eigen::Isometry3d& T_camera_board) const {
    Eigen::Matrix3d plane;
    plane.col(0) = T_camera_board.linear().col(0);
    plane.col(1) = T_camera_board.linear().col(1);
    plane.col(2) = T_camera_board.translation();
    const double per_mm = kTexelsPerSquare / board_.square_mm;
    Eigen::Matrix3d A;
    A << per_mm, 0.0, kTexelsPerSquare - 0.5, 0.0, per_mm, kTexelsPerSquare - 0.5, 0.0, 0.0, 1.0;
    return A * plane.inverse();
  }

  [[nodiscard]] bool on_paper(const Eigen::Matrix3d& H, const Eigen::Vector3d& ray) const {
    const Eigen::Vector3d t = H * ray;
    const double u = t.x() / t.z(), v = t.y() / t.z();
    return u >= -0.5 && v >= -0.5 && u <= paper_.cols - 0.5 && v <= paper_.rows - 0.5;
  }

  // The pixels the paper may cover: a coarse grid of rays, every cell with a corner on the
  // paper (the paper is convex and larger than a cell), grown by a cell.
  [[nodiscard]] cv::Rect paper_box(const Eigen::Matrix3d& H) const {
    constexpr int kCell = 8;
    int x0 = rays_.width(), y0 = rays_.height(), x1 = -1, y1 = -1;
    for (int y = 0; y <= rays_.height() + kCell; y += kCell)
      for (int x = 0; x <= rays_.width() + kCell; x += kCell) {
        if (!on_paper(H, rays_.ray_at(x, y))) continue;
        x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
      }
    if (x1 < 0) return {};
    const cv::Rect grown(x0 - kCell, y0 - kCell, x1 - x0 + 2 * kCell + 1, y1 - y0 + 2 * kCell + 1);
    return grown & cv::Rect(0, 0, rays_.width(), rays_.height());
  }

  // Each pixel of `box`: the mean of s x s rays. cv::resize places a factor-s enlargement's
  // samples at (i + 1/2) / s - 1/2, exactly the rays' sub-pixel positions, and the map is
  // smooth; only the box's outermost half pixel is clamped rather than extrapolated. The
  // sheet's coverage is sampled alongside, so its edge is antialiased like the squares.
  void draw_paper(cv::Mat& image, const cv::Rect& box, const Eigen::Matrix3d& H, int s) {
    Work& w = work_;
    cv::resize(rays_.mat()(box), w.rays, cv::Size(box.width * s, box.height * s), 0.0, 0.0, cv::INTER_LINEAR);
    cv::Mat h(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) h.at<double>(r, c) = H(r, c);
    cv::perspectiveTransform(w.rays, w.texels, h);
    cv::remap(paper_, w.paper, w.texels, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0.0));
    cv::remap(ones_, w.cover, w.texels, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0.0));
    cv::resize(w.paper, w.mean_paper, box.size(), 0.0, 0.0, cv::INTER_AREA);
    cv::resize(w.cover, w.share, box.size(), 0.0, 0.0, cv::INTER_AREA);
    // pixel = paper's mean + background * (1 - paper's share)
    cv::Mat roi = image(box);
    for (int y = 0; y < box.height; ++y) {
      float* out = roi.ptr<float>(y);
      const float* p = w.mean_paper.ptr<float>(y);
      const float* a = w.share.ptr<float>(y);
      for (int x = 0; x < box.width; ++x) out[x] = p[x] + out[x] * (1.0f - a[x]);
    }
  }

  struct Work {
    cv::Mat image, rays, texels, paper, cover, mean_paper, share;
  };

  detail::RayMap rays_;
  CharucoBoard board_;
  cv::Mat paper_;       // CV_32F grey levels, margin included
  cv::Mat ones_;        // CV_32F, the paper's size: its coverage
  cv::Mat background_;  // CV_8U
  Work work_;
};

// Writes dir/camera_<c>/board_<NNN>.png for every camera of the scene and every shot: the
// images otrack-calibrate (--rig) takes, paired across cameras by their number. The noise
// is the scene's. Throws FileError on a write failure.
inline void write_board_views(const SceneConfig& scene, const std::filesystem::path& dir, const BoardViewsOptions& options = {}) {
  const std::vector<Eigen::Isometry3d> shots = board_shots(scene, options);
  for (std::size_t c = 0; c < scene.rig.size(); ++c) {
    const CameraModel& camera = scene.rig[c];
    BoardRenderer renderer(camera, options.board, detail::mix_seed(options.seed, 1000 + c));
    const std::filesystem::path folder = dir / ("camera_" + std::to_string(c));
    std::filesystem::create_directories(folder);
    for (std::size_t s = 0; s < shots.size(); ++s) {
      const cv::Mat image = renderer.render(camera.T_camera_rig() * shots[s], scene.noise_sigma,
                                            detail::mix_seed(options.seed, c * 1000003 + s), options.supersample);
      char name[32];
      std::snprintf(name, sizeof name, "board_%03zu.png", s);
      if (!cv::imwrite((folder / name).string(), image)) throw FileError(folder / name, "cannot write the board view");
    }
  }
}

}  // namespace otrack
