// Camera files (formats.md): what OpenCV's calibration sample writes must load, what otrack
// writes must load back exactly (and in OpenCV), and every broken file must say which file
// and which key is wrong.

#include <catch2/catch.hpp>

#include "test_support.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <otrack/io/camera_yaml.hpp>

namespace fs = std::filesystem;
using Catch::Matchers::Contains;

namespace {

// A fresh directory per test, removed afterwards.
using otrack_test::TempDir;

using otrack_test::read_text;

std::string matrix(const std::string& key, int rows, int cols, const std::string& data, const std::string& dt = "d") {
  return otrack::detail::concat(key, ": !!opencv-matrix\n   rows: ", std::to_string(rows), "\n   cols: ",
                                std::to_string(cols), "\n   dt: ", dt, "\n   data: [ ", data, " ]\n");
}

const std::string kSize = "image_width: 640\nimage_height: 480\n";
const std::string kK = matrix("camera_matrix", 3, 3, "500., 0., 320., 0., 510., 240., 0., 0., 1.");
const std::string kD = matrix("distortion_coefficients", 5, 1, "0.1, -0.2, 0.001, -0.002, 0.05");

std::string camera_file(const std::string& body) { return "%YAML:1.0\n---\n" + body; }

// The message of the FileError that `f` throws (and a failed check if it throws none).
template <class F>
std::string file_error(F&& f, const fs::path& expected_path) {
  try {
    f();
  } catch (const otrack::FileError& e) {
    CHECK(e.path() == expected_path);
    return e.what();
  } catch (const std::exception& e) {
    FAIL_CHECK("threw something other than otrack::FileError: " << e.what());
    return {};
  }
  FAIL_CHECK("did not throw");
  return {};
}

// An installed sample file of Debian's opencv-doc, or the copy in tests/data when the
// package is not installed (so the test always runs).
fs::path sample(const std::string& installed, const std::string& name) {
  const fs::path p = fs::path(installed) / name;
  if (fs::exists(p)) return p;
  return fs::path(OTRACK_TEST_DATA_DIR) / name;
}

otrack::CameraModel full_camera(const double* d, std::size_t n) {
  otrack::CameraModel c;
  Eigen::Matrix3d K;
  // Values without short decimal forms, so that a lossy writer would show.
  K << 1400.123456789012, 0.25, 960.0 / 7.0, 0.0, 1399.0 / 3.0, 540.000000000001, 0.0, 0.0, 1.0;
  c.set_camera_matrix(K);
  c.set_image_size(1920, 1080);
  c.set_distortion(d, n);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1.0, -2.0, 0.5).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(-120.0 / 7.0, 3.0e-5, 1234.5678901234);
  c.set_T_camera_rig(T);
  return c;
}

void require_same(const otrack::CameraModel& a, const otrack::CameraModel& b) {
  CHECK(a.width() == b.width());
  CHECK(a.height() == b.height());
  CHECK(a.K() == b.K());
  CHECK(a.distortion_count() == b.distortion_count());
  CHECK(a.distortion() == b.distortion());
  CHECK(a.T_camera_rig().matrix() == b.T_camera_rig().matrix());
}

}  // namespace

TEST_CASE("save_camera then load_camera gives back exactly the same camera") {
  TempDir tmp;
  const double d14[14] = {-0.2663726090966068, -0.03858889892230465, 1.783194704285296e-3, -2.812210044111547e-4,
                          0.2383915308087849,  1.0 / 3.0,           -1.0 / 7.0,           1e-300,
                          2e-5,                -3e-6,               4e-7,                 -5e-8,
                          1e-3,                -2e-3};
  for (std::size_t n : {4u, 5u, 8u, 12u, 14u}) {
    INFO(n << " coefficients");
    const otrack::CameraModel camera = full_camera(d14, n);
    const fs::path p = tmp.dir / otrack::detail::concat("camera_", std::to_string(n), ".yaml");
    otrack::save_camera(p, camera);
    require_same(otrack::load_camera(p), camera);
  }

  SECTION("a camera at the rig origin stays there") {
    otrack::CameraModel camera(640, 480, 500.0, 500.0, 319.5, 239.5);
    const double d5[5] = {0.1, 0.0, 0.0, 0.0, 0.0};
    camera.set_distortion(d5, 5);
    const fs::path p = tmp.dir / "reference.yaml";
    otrack::save_camera(p, camera);
    require_same(otrack::load_camera(p), camera);
    CHECK_THAT(read_text(p), !Contains("rotation"));
  }
}

TEST_CASE("what save_camera writes is OpenCV FileStorage YAML in the calibration sample's layout") {
  TempDir tmp;
  const double d5[5] = {0.1, -0.2, 0.001, -0.002, 0.05};
  const otrack::CameraModel camera = full_camera(d5, 5);
  const fs::path p = tmp.dir / "camera.yml";
  otrack::save_camera(p, camera);

  cv::FileStorage fs(p.string(), cv::FileStorage::READ);
  REQUIRE(fs.isOpened());
  CHECK(static_cast<int>(fs["image_width"]) == 1920);
  CHECK(static_cast<int>(fs["image_height"]) == 1080);
  cv::Mat K, D, R, t;
  fs["camera_matrix"] >> K;
  fs["distortion_coefficients"] >> D;
  fs["rotation"] >> R;
  fs["translation"] >> t;
  REQUIRE(K.rows == 3);
  REQUIRE(K.cols == 3);
  REQUIRE(K.type() == CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) CHECK(K.at<double>(r, c) == camera.K()(r, c));
  REQUIRE(D.total() == 5);
  for (int i = 0; i < 5; ++i) CHECK(D.at<double>(i) == d5[i]);
  REQUIRE(R.rows == 3);
  REQUIRE(R.cols == 3);
  REQUIRE(t.total() == 3);
  CHECK(t.at<double>(2) == camera.T_camera_rig().translation().z());
}

TEST_CASE("load_camera reads the file OpenCV's calibration sample wrote (opencv-doc's left_intrinsics.yml)") {
  const fs::path p = sample("/usr/share/doc/opencv-doc/examples/data", "left_intrinsics.yml");
  INFO(p);
  const otrack::CameraModel c = otrack::load_camera(p);
  CHECK(c.width() == 640);
  CHECK(c.height() == 480);
  CHECK(c.fx() == 5.3591573396163199e+02);
  CHECK(c.fy() == 5.3591573396163199e+02);
  CHECK(c.cx() == 3.4228315473308373e+02);
  CHECK(c.cy() == 2.3557082909788173e+02);
  REQUIRE(c.distortion_count() == 5);
  CHECK(c.distortion()[0] == -2.6637260909660682e-01);
  CHECK(c.distortion()[4] == 2.3839153080878486e-01);
  CHECK(c.T_camera_rig().matrix() == Eigen::Matrix4d::Identity());

  SECTION("the copy in tests/data is the installed file") {
    const fs::path installed = "/usr/share/doc/opencv-doc/examples/data/left_intrinsics.yml";
    if (fs::exists(installed)) {
      CHECK(read_text(installed) == read_text(fs::path(OTRACK_TEST_DATA_DIR) / "left_intrinsics.yml"));
    }
  }
}

TEST_CASE("load_camera reads a 1x5 distortion row as OpenCV's aruco calibration sample writes it") {
  const fs::path p = sample("/usr/share/doc/opencv-doc/examples/aruco", "tutorial_camera_charuco.yml");
  INFO(p);
  const otrack::CameraModel c = otrack::load_camera(p);
  CHECK(c.width() == 640);
  CHECK(c.fy() == 4.5676707935146891e+02);
  REQUIRE(c.distortion_count() == 5);
  CHECK(c.distortion()[4] == 2.9542589406810080e+00);
}

TEST_CASE("load_camera refuses a file without image size (aruco's tutorial_camera_params.yml) and says so") {
  const fs::path p = sample("/usr/share/doc/opencv-doc/examples/aruco", "tutorial_camera_params.yml");
  const std::string m = file_error([&] { (void)otrack::load_camera(p); }, p);
  CHECK_THAT(m, Contains("tutorial_camera_params.yml") && Contains("'image_width'") && Contains("missing"));
}

TEST_CASE("load_camera reads what cv::FileStorage writes from calibrateCamera-like output, 5x1 and 1x5") {
  TempDir tmp;
  for (bool row : {false, true}) {
    const fs::path p = tmp.dir / (row ? "row.yml" : "col.yml");
    {
      cv::FileStorage out(p.string(), cv::FileStorage::WRITE);
      out << "calibration_time" << "Mon 01 Jan 2024 12:00:00 PM CET";
      out << "nframes" << 13 << "image_width" << 1280 << "image_height" << 720;
      out << "flags" << 0;
      out << "camera_matrix" << cv::Mat((cv::Mat_<double>(3, 3) << 900.5, 0, 640.25, 0, 901.5, 360.75, 0, 0, 1));
      const cv::Mat d = cv::Mat((cv::Mat_<double>(1, 5) << 0.01, -0.02, 0.003, -0.004, 0.005));
      out << "distortion_coefficients" << (row ? d : cv::Mat(d.t()));
      out << "avg_reprojection_error" << 0.25;
      out << "per_view_reprojection_errors" << cv::Mat((cv::Mat_<float>(2, 1) << 0.2f, 0.3f));
    }
    const otrack::CameraModel c = otrack::load_camera(p);
    CHECK(c.width() == 1280);
    CHECK(c.cy() == 360.75);
    REQUIRE(c.distortion_count() == 5);
    CHECK(c.distortion()[1] == -0.02);
    CHECK(c.distortion()[4] == 0.005);
  }
}

TEST_CASE("load_camera accepts the aliases cameraMatrix and distCoeffs, float matrices and 4..14 coefficients") {
  TempDir tmp;
  SECTION("aliases") {
    const auto p = tmp.write("alias.yml", camera_file(kSize + matrix("cameraMatrix", 3, 3, "500., 0., 320., 0., 510., 240., 0., 0., 1.") +
                                                      matrix("distCoeffs", 1, 4, "0.1, -0.2, 0.001, -0.002")));
    const otrack::CameraModel c = otrack::load_camera(p);
    CHECK(c.fy() == 510.0);
    REQUIRE(c.distortion_count() == 4);
    CHECK(c.distortion()[3] == -0.002);
  }
  SECTION("a matrix map without the !!opencv-matrix tag") {
    const auto p = tmp.write("untagged.yml", camera_file(kSize + "camera_matrix:\n   rows: 3\n   cols: 3\n   data: [ 500., 0., 320., 0., 510., 240., 0., 0., 1. ]\n" + kD));
    CHECK(otrack::load_camera(p).fy() == 510.0);
  }
  SECTION("dt: f") {
    const auto p = tmp.write("float.yml", camera_file(kSize + matrix("camera_matrix", 3, 3, "500., 0., 320., 0., 510., 240., 0., 0., 1.", "f") +
                                                      matrix("distortion_coefficients", 5, 1, "0.5, 0., 0., 0., 0.", "f")));
    const otrack::CameraModel c = otrack::load_camera(p);
    CHECK(c.fx() == 500.0);
    CHECK(c.distortion()[0] == 0.5);
  }
  for (int n : {4, 5, 8, 12, 14}) {
    std::string data;
    for (int i = 0; i < n; ++i) {
      if (i > 0) data += ", ";
      data += std::to_string(0.001 * (i + 1));
    }
    const auto p = tmp.write(otrack::detail::concat("d", std::to_string(n), ".yml"),
                             camera_file(kSize + kK + matrix("distortion_coefficients", n, 1, data)));
    CHECK(otrack::load_camera(p).distortion_count() == static_cast<std::size_t>(n));
  }
}

TEST_CASE("load_camera reads a rig pose: rotation as 3x3 or as a Rodrigues vector, translation in mm") {
  TempDir tmp;
  const Eigen::Vector3d rvec(0.1, -0.2, 0.3);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(rvec.norm(), rvec.normalized()).toRotationMatrix();
  const std::string t = matrix("translation", 3, 1, "-100.5, 2.25, 30.");

  const auto vec = tmp.write("rvec.yml", camera_file(kSize + kK + kD + matrix("rotation", 3, 1, "0.1, -0.2, 0.3") + t));
  const otrack::CameraModel a = otrack::load_camera(vec);
  CHECK(a.T_camera_rig().linear().isApprox(R, 1e-12));
  CHECK(a.T_camera_rig().translation() == Eigen::Vector3d(-100.5, 2.25, 30.0));

  std::ostringstream data;
  data.precision(17);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) data << (r || c ? ", " : "") << R(r, c);
  const auto mat = tmp.write("rmat.yml", camera_file(kSize + kK + kD + matrix("rotation", 3, 3, data.str()) + t));
  CHECK(otrack::load_camera(mat).T_camera_rig().linear().isApprox(R, 1e-15));

  SECTION("a rotation typed with few digits is made orthonormal") {
    const auto typed = tmp.write("typed.yml", camera_file(kSize + kK + kD +
                                                          matrix("rotation", 3, 3, "0.7071, -0.7071, 0., 0.7071, 0.7071, 0., 0., 0., 1.") + t));
    const Eigen::Matrix3d Rt = otrack::load_camera(typed).T_camera_rig().linear();
    CHECK((Rt.transpose() * Rt - Eigen::Matrix3d::Identity()).norm() < 1e-12);
  }
}

TEST_CASE("every kind of broken camera file is a FileError naming the file and the key") {
  TempDir tmp;
  struct Case {
    const char* file;
    std::string text;
    std::vector<std::string> expected;  // besides the file name
  };
  const std::vector<Case> cases = {
      {"no_width.yml", camera_file("image_height: 480\n" + kK + kD), {"'image_width'", "missing"}},
      {"zero_height.yml", camera_file("image_width: 640\nimage_height: 0\n" + kK + kD), {"'image_height'", "> 0"}},
      {"neg_width.yml", camera_file("image_width: -640\nimage_height: 480\n" + kK + kD), {"'image_width'", "> 0"}},
      {"text_width.yml", camera_file("image_width: wide\nimage_height: 480\n" + kK + kD), {"'image_width'", "number"}},
      {"no_matrix.yml", camera_file(kSize + kD), {"'camera_matrix'", "missing", "cameraMatrix"}},
      {"matrix_3x1.yml", camera_file(kSize + matrix("camera_matrix", 3, 1, "1., 2., 3.") + kD),
       {"'camera_matrix'", "expected a 3x3 matrix, got 3x1"}},
      {"matrix_short.yml", camera_file(kSize + matrix("camera_matrix", 3, 3, "1., 2., 3.") + kD),
       {"'camera_matrix'", "9 data values, got 3"}},
      {"matrix_text.yml", camera_file(kSize + "camera_matrix: \"identity\"\n" + kD), {"'camera_matrix'", "matrix"}},
      {"matrix_3c.yml",
       camera_file(kSize + "camera_matrix:\n   rows: 1\n   cols: 3\n   dt: \"3d\"\n   data: [ 1., 2., 3., 4., 5., 6., 7., 8., 9. ]\n" + kD),
       {"'camera_matrix'", "single-channel"}},
      {"fx_zero.yml", camera_file(kSize + matrix("camera_matrix", 3, 3, "0., 0., 320., 0., 500., 240., 0., 0., 1.") + kD),
       {"'camera_matrix'", "focal", "> 0"}},
      {"fy_negative.yml", camera_file(kSize + matrix("camera_matrix", 3, 3, "500., 0., 320., 0., -500., 240., 0., 0., 1.") + kD),
       {"'camera_matrix'", "focal"}},
      {"last_row.yml", camera_file(kSize + matrix("camera_matrix", 3, 3, "500., 0., 320., 0., 500., 240., 0., 0., 2.") + kD),
       {"'camera_matrix'", "0 0 1"}},
      {"nan.yml", camera_file(kSize + matrix("camera_matrix", 3, 3, "500., 0., .nan, 0., 500., 240., 0., 0., 1.") + kD),
       {"camera_matrix[2]", "finite"}},
      {"inf_dist.yml", camera_file(kSize + kK + matrix("distortion_coefficients", 5, 1, "0., .inf, 0., 0., 0.")),
       {"distortion_coefficients[1]", "finite"}},
      {"no_dist.yml", camera_file(kSize + kK), {"'distortion_coefficients'", "missing", "distCoeffs"}},
      {"dist_6.yml", camera_file(kSize + kK + matrix("distortion_coefficients", 6, 1, "0., 0., 0., 0., 0., 0.")),
       {"'distortion_coefficients'", "4, 5, 8, 12 or 14", "6x1"}},
      {"dist_2x2.yml", camera_file(kSize + kK + matrix("distortion_coefficients", 2, 2, "0., 0., 0., 0.")),
       {"'distortion_coefficients'", "2x2"}},
      {"rot_no_t.yml", camera_file(kSize + kK + kD + matrix("rotation", 3, 1, "0., 0., 0.")), {"'translation'", "missing"}},
      {"t_no_rot.yml", camera_file(kSize + kK + kD + matrix("translation", 3, 1, "0., 0., 0.")), {"'rotation'", "missing"}},
      {"rot_bad.yml", camera_file(kSize + kK + kD + matrix("rotation", 3, 3, "1., 0., 0., 0., 2., 0., 0., 0., 1.") +
                                  matrix("translation", 3, 1, "0., 0., 0.")),
       {"'rotation'", "not a rotation"}},
      {"rot_mirror.yml", camera_file(kSize + kK + kD + matrix("rotation", 3, 3, "-1., 0., 0., 0., 1., 0., 0., 0., 1.") +
                                     matrix("translation", 3, 1, "0., 0., 0.")),
       {"'rotation'", "det"}},
      {"rot_2x2.yml", camera_file(kSize + kK + kD + matrix("rotation", 2, 2, "1., 0., 0., 1.") +
                                  matrix("translation", 3, 1, "0., 0., 0.")),
       {"'rotation'", "2x2"}},
      {"t_4.yml", camera_file(kSize + kK + kD + matrix("rotation", 3, 1, "0., 0., 0.") +
                              matrix("translation", 4, 1, "0., 0., 0., 1.")),
       {"'translation'", "4x1"}},
      {"fisheye.yml", camera_file(kSize + "fisheye_model: 1\n" + kK + matrix("distortion_coefficients", 4, 1, "0., 0., 0., 0.")),
       {"'fisheye_model'", "not supported"}},
      {"parse.yml", "%YAML:1.0\n---\nimage_width: 640\ncamera_matrix: [ 1, 2\nfoo: }}}\n", {"parse"}},
      {"no_header.yml", kSize + kK + kD, {"%YAML:1.0"}},
      {"empty.yml", "", {"empty"}},
  };
  for (const Case& c : cases) {
    INFO(c.file);
    const fs::path p = tmp.write(c.file, c.text);
    const std::string m = file_error([&] { (void)otrack::load_camera(p); }, p);
    CHECK_THAT(m, Contains(c.file));
    for (const std::string& e : c.expected) CHECK_THAT(m, Contains(e));
  }

  SECTION("a parse error names the line OpenCV stopped at") {
    const fs::path p = tmp.write("line.yml", "%YAML:1.0\n---\nimage_width: 640\ncamera_matrix: [ 1, 2\nfoo: }}}\n");
    CHECK_THAT(file_error([&] { (void)otrack::load_camera(p); }, p), Contains("line.yml:"));
  }
  SECTION("a missing file or a directory") {
    const fs::path missing = tmp.dir / "no_such_camera.yml";
    CHECK_THAT(file_error([&] { (void)otrack::load_camera(missing); }, missing),
               Contains("no_such_camera.yml") && Contains("no such file"));
    CHECK_THAT(file_error([&] { (void)otrack::load_camera(tmp.dir); }, tmp.dir), Contains("directory"));
  }
  SECTION("saving a camera that could not be loaded back") {
    const fs::path p = tmp.dir / "unset.yml";
    CHECK_THAT(file_error([&] { otrack::save_camera(p, otrack::CameraModel{}); }, p),
               Contains("unset.yml") && Contains("not a valid camera"));
    CHECK_FALSE(fs::exists(p));
  }
  SECTION("saving where no directory is") {
    const fs::path p = tmp.dir / "no_dir" / "camera.yml";
    CHECK_THAT(file_error([&] { otrack::save_camera(p, otrack::CameraModel(640, 480, 500, 500, 320, 240)); }, p),
               Contains("camera.yml") && Contains("does not exist"));
  }
}
