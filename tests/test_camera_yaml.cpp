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

#include <otrack/calib/calibration_yaml.hpp>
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

// A file load_camera must refuse, and what its message must say besides the file name (the
// key and the problem).
struct Refused {
  const char* file;
  std::string text;
  std::vector<std::string> expected;
};

void check_refused(const TempDir& tmp, const std::vector<Refused>& cases) {
  for (const Refused& c : cases) {
    INFO(c.file);
    const fs::path p = tmp.write(c.file, c.text);
    const std::string m = file_error([&] { (void)otrack::load_camera(p); }, p);
    CHECK_THAT(m, Contains(c.file));
    for (const std::string& e : c.expected) CHECK_THAT(m, Contains(e));
  }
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
  check_refused(tmp, {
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
  });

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
    CHECK_THAT(file_error([&] { otrack::save_camera(p, otrack::CameraModel(640, 480, 500, 500, 700, 240)); }, p),
               Contains("not a valid camera") && Contains("cx 700"));
    CHECK_FALSE(fs::exists(p));
  }
  SECTION("saving where no directory is") {
    const fs::path p = tmp.dir / "no_dir" / "camera.yml";
    CHECK_THAT(file_error([&] { otrack::save_camera(p, otrack::CameraModel(640, 480, 500, 500, 320, 240)); }, p),
               Contains("camera.yml") && Contains("does not exist"));
  }
}

// Issue 15, "Bad files": each way a camera file can be wrong is refused with a message that
// names the file, the key and the problem (formats.md, "What a loader refuses").

TEST_CASE("a camera file cut short is refused, naming the key it was cut in") {
  TempDir tmp;
  check_refused(tmp, {
      {"cut_key.yml", camera_file(kSize + "camera_matr"), {"cut_key.yml:5:", "'camera_matr'", "cut short"}},
      {"cut_data.yml", camera_file(kSize + kK.substr(0, kK.find("240."))), {"cut_data.yml:9:", "'camera_matrix'", "cut short"}},
      {"cut_rows.yml", camera_file(kSize + "camera_matrix: !!opencv-matrix\n   rows: 3\n"),
       {"'camera_matrix.cols'", "missing", "cut short"}},
      {"cut_value.yml", camera_file(kSize + kK + "distortion_coefficients: !!opencv-matrix\n   rows: 5\n   cols: 1\n   dt: d\n   data:"),
       {"'distortion_coefficients.data'", "expected a sequence of numbers, got nothing", "cut short"}},
      {"cut_header.yml", "%YAML:1.0\n---\n", {"no keys", "cut short"}},
      {"cut_attribute.yml", "<?xml version=", {"ends after '='", "cut short"}},  // crashed OpenCV's XML parser
  });

  SECTION("cut at any byte: a FileError naming a key, or (cut between keys) a camera") {
    const std::string full = camera_file(kSize + kK + kD + matrix("rotation", 3, 1, "0.1, -0.2, 0.3") +
                                         matrix("translation", 3, 1, "-100.5, 2.25, 30."));
    const std::size_t header = camera_file("").size();
    int refused = 0;
    for (std::size_t n = header + 1; n < full.size(); ++n) {
      INFO("cut after " << n << " bytes: ..." << full.substr(n > 20 ? n - 20 : 0, n > 20 ? 20 : n));
      const fs::path p = tmp.write("cut.yml", full.substr(0, n));
      try {
        (void)otrack::load_camera(p);
      } catch (const otrack::FileError& e) {
        ++refused;
        CHECK_FALSE(e.key().empty());
        CHECK_THAT(e.what(), Contains("cut.yml") && Contains(otrack::detail::concat("key '", e.key(), "'")));
      }
    }
    CHECK(refused > static_cast<int>(full.size() - header) - 10);  // only cuts between keys (and in the last number) load
  }
}

TEST_CASE("a camera file with a value of the wrong type is refused, naming the key") {
  TempDir tmp;
  const std::string t = matrix("translation", 3, 1, "0., 0., 0.");
  check_refused(tmp, {
      {"width_list.yml", camera_file("image_width: [ 640 ]\nimage_height: 480\n" + kK + kD),
       {"'image_width'", "expected a number, got a sequence"}},
      {"width_fraction.yml", camera_file("image_width: 640.5\nimage_height: 480\n" + kK + kD),
       {"'image_width'", "whole number"}},
      {"height_empty.yml", camera_file("image_width: 640\nimage_height:\n" + kK + kD), {"height_empty.yml:4:", "'image_height'", "has no value"}},
      {"height_blank.yml", camera_file("image_width: 640\nimage_height: \"\"\n" + kK + kD), {"'image_height'", "expected a number, got nothing"}},
      {"data_text.yml", camera_file(kSize + matrix("camera_matrix", 3, 3, "500., 0., abc, 0., 510., 240., 0., 0., 1.") + kD),
       {"'camera_matrix[2]'", "expected a number, got a string"}},
      {"data_list.yml", camera_file(kSize + matrix("camera_matrix", 3, 3, "[ 500., 0., 320. ], 0., 510., 240., 0., 0., 1., 2., 3.") + kD),
       {"'camera_matrix[0]'", "expected a number, got a sequence"}},
      {"data_map.yml", camera_file(kSize + "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: { a: 1 }\n" + kD),
       {"'camera_matrix.data'", "expected a sequence of numbers, got a map"}},
      {"rows_text.yml", camera_file(kSize + "camera_matrix: !!opencv-matrix\n   rows: three\n   cols: 3\n   dt: d\n   data: [ 1. ]\n" + kD),
       {"'camera_matrix.rows'", "expected a whole number, got a string"}},
      {"dist_scalar.yml", camera_file(kSize + kK + "distortion_coefficients: 0.1\n"),
       {"'distortion_coefficients'", "expected a matrix", "got a number"}},
      {"rotation_text.yml", camera_file(kSize + kK + kD + "rotation: identity\n" + t), {"'rotation'", "expected a matrix", "got a string"}},
      {"fisheye_text.yml", camera_file(kSize + "fisheye_model: \"no\"\n" + kK + kD), {"'fisheye_model'", "expected 0 or 1"}},
  });
}

TEST_CASE("a camera file with NaN or infinite values is refused, naming the key") {
  TempDir tmp;
  const std::string t = matrix("translation", 3, 1, "0., 0., 0.");
  check_refused(tmp, {
      // .Nan, .Inf and -.Inf are how cv::FileStorage writes them; .nan and .inf are YAML's.
      {"nan_fx.yml", camera_file(kSize + matrix("camera_matrix", 3, 3, ".Nan, 0., 320., 0., 510., 240., 0., 0., 1.") + kD),
       {"'camera_matrix[0]'", "expected a finite number, got NaN"}},
      {"inf_width.yml", camera_file("image_width: .inf\nimage_height: 480\n" + kK + kD), {"'image_width'", "finite", "inf"}},
      {"inf_dist.yml", camera_file(kSize + kK + matrix("distortion_coefficients", 5, 1, "0., 0., 0., 0., -.Inf")),
       {"'distortion_coefficients[4]'", "finite", "-inf"}},
      {"nan_rvec.yml", camera_file(kSize + kK + kD + matrix("rotation", 3, 1, "0., .Nan, 0.") + t), {"'rotation[1]'", "finite"}},
      {"inf_t.yml", camera_file(kSize + kK + kD + matrix("rotation", 3, 1, "0., 0., 0.") + matrix("translation", 3, 1, "0., 0., .Inf")),
       {"'translation[2]'", "finite"}},
  });

  SECTION("as OpenCV writes a failed calibration") {
    const fs::path p = tmp.dir / "failed.yml";
    {
      cv::FileStorage out(p.string(), cv::FileStorage::WRITE);
      out << "image_width" << 640 << "image_height" << 480;
      out << "camera_matrix" << cv::Mat((cv::Mat_<double>(3, 3) << 500., 0., 320., 0., std::nan(""), 240., 0., 0., 1.));
      out << "distortion_coefficients" << cv::Mat::zeros(5, 1, CV_64F);
    }
    CHECK_THAT(file_error([&] { (void)otrack::load_camera(p); }, p),
               Contains("failed.yml") && Contains("'camera_matrix[4]'") && Contains("finite"));
  }
}

TEST_CASE("a singular or non-positive camera matrix, or one for another image size, is refused") {
  TempDir tmp;
  const auto K = [](const std::string& data) { return matrix("camera_matrix", 3, 3, data); };
  check_refused(tmp, {
      {"K_zero.yml", camera_file(kSize + K("0., 0., 0., 0., 0., 0., 0., 0., 0.") + kD), {"'camera_matrix'", "focal lengths must be > 0"}},
      {"K_negative.yml", camera_file(kSize + K("-500., 0., 320., 0., 510., 240., 0., 0., 1.") + kD), {"'camera_matrix'", "fx -500"}},
      {"K_det0.yml", camera_file(kSize + K("1e-200, 0., 320., 0., 1e-200, 240., 0., 0., 1.") + kD),
       {"K_det0.yml:5:", "'camera_matrix'", "singular", "det = 0"}},
      {"K_row.yml", camera_file(kSize + K("500., 0., 320., 0., 510., 240., 0.1, 0., 1.") + kD), {"'camera_matrix'", "[fx s cx; 0 fy cy; 0 0 1]"}},
      {"cx_outside.yml", camera_file(kSize + K("500., 0., 700., 0., 510., 240., 0., 0., 1.") + kD),
       {"'camera_matrix'", "principal point (cx 700, cy 240) lies outside the 640x480 image"}},
      {"cy_negative.yml", camera_file(kSize + K("500., 0., 320., 0., 510., -2., 0., 0., 1.") + kD), {"'camera_matrix'", "cy -2", "outside"}},
      {"other_size.yml", camera_file("image_width: 300\nimage_height: 400\n" + kK + kD), {"'camera_matrix'", "outside the 300x400 image"}},
  });
}

TEST_CASE("a camera file that gives a key twice is refused (cv::FileStorage would read the first)") {
  TempDir tmp;
  check_refused(tmp, {
      {"twice.yml", camera_file(kSize + kK + kD + "image_width: 1280\n"), {"twice.yml:15:", "'image_width'", "duplicate key"}},
      {"twice_rows.yml", camera_file(kSize + "camera_matrix: !!opencv-matrix\n   rows: 3\n   rows: 1\n   cols: 3\n   dt: d\n"
                                             "   data: [ 500., 0., 320., 0., 510., 240., 0., 0., 1. ]\n" + kD),
       {"'camera_matrix.rows'", "duplicate key"}},
  });
}

TEST_CASE("input OpenCV's parser would crash or hang on is refused before it sees it") {
  TempDir tmp;
  const fs::path b64 = tmp.dir / "base64.yml";
  {
    cv::FileStorage out(b64.string(), cv::FileStorage::WRITE | cv::FileStorage::BASE64);
    out << "image_width" << 640 << "image_height" << 480;
    out << "camera_matrix" << cv::Mat((cv::Mat_<double>(3, 3) << 500., 0., 320., 0., 510., 240., 0., 0., 1.));
    out << "distortion_coefficients" << cv::Mat::zeros(5, 1, CV_64F);
  }
  // The matrix header "1d" (one channel of doubles) made "34": OpenCV 4.6 loops forever on it.
  std::string damaged_base64 = read_text(b64);
  damaged_base64.replace(damaged_base64.find("MWQg"), 4, "MzQg");
  std::string elements;
  for (int i = 0; i < 100000; ++i) elements += "<a>";
  check_refused(tmp, {
      // Each of these crashed (stack overflow) or hung OpenCV 4.6.
      {"deep.yml", camera_file("image_width: " + std::string(100000, '[')), {"deep.yml:3:", "'image_width'", "nested more than 64 levels"}},
      {"deep_xml.yml", "<?xml version=\"1.0\"?>\n<opencv_storage>\n" + elements, {"deep_xml.yml:3:", "nested more than 64 levels"}},
      {"damaged_base64.yml", damaged_base64, {"'camera_matrix'", "base64"}},
      // These OpenCV refuses with a std::length_error, or a message that names no cause.
      {"damaged_tag.yml", camera_file(kSize + kK + "distortion_coefficients: !5!opencv-matrix\n   rows: 5\n   cols: 1\n   dt: d\n"
                                                   "   :data: [ 0.1, -0.2, 0.001, -0.002, 0.05 ]\n"),
       {"cannot parse"}},
      {"binary.yml", std::string("\x7f" "ELF\x02\x01\x01\0\0\0", 10), {"binary.yml:1:", "NUL byte", "not a text file"}},
      // OpenCV 4.6 loops for ever on a line indented less than an indented first key (fuzzing).
      {"dedent.yml", "%YAML:1.0\n image_width: 640\nx---x\n", {"dedent.yml:3:", "indented less than the first key (line 2)"}},
      {"dedent_after_comment.yml", "%YAML:1.0\n image_width: 640 # [\nx---x\n", {"dedent_after_comment.yml:3:", "indented less"}},
      {"dashes.yml", "%YAML:1.0\n---@image_width: 640\nim--@ida ]\n", {"dashes.yml:2:", "'--' inside a line"}},
      {"dedent_after_string.yml", "%YAML:1.0\n camera_name: \"a[b\"\nx---x\n", {"dedent_after_string.yml:3:", "indented less"}},
  });
  SECTION("a file cv::FileStorage::BASE64 wrote is refused too, saying why") {
    CHECK_THAT(file_error([&] { (void)otrack::load_camera(b64); }, b64), Contains("base64") && Contains("cv::FileStorage::BASE64"));
  }
}

TEST_CASE("unknown keys in a camera file are warned about, naming file, line and key, calibration programs' keys are not") {
  TempDir tmp;
  const fs::path p = tmp.write("extra.yml", camera_file(kSize + kK + kD + "rotaton: [ 0.1, 0.2, 0.3 ]\nmy_note: hello\n"));
  std::vector<std::string> warnings;
  const otrack::CameraModel c = otrack::load_camera(p, &warnings);
  CHECK(c.fx() == 500.0);
  CHECK(c.T_camera_rig().matrix() == Eigen::Matrix4d::Identity());
  REQUIRE(warnings.size() == 2);
  CHECK_THAT(warnings[0], Contains("extra.yml:15: key 'rotaton': unknown key, ignored; did you mean 'rotation'?"));
  CHECK_THAT(warnings[1], Contains("extra.yml:16: key 'my_note': unknown key, ignored") && Contains("otrack reads"));

  SECTION("the files OpenCV's samples wrote") {
    for (const fs::path& sample_file : {sample("/usr/share/doc/opencv-doc/examples/data", "left_intrinsics.yml"),
                                        sample("/usr/share/doc/opencv-doc/examples/aruco", "tutorial_camera_charuco.yml")}) {
      INFO(sample_file);
      warnings.clear();
      (void)otrack::load_camera(sample_file, &warnings);
      CHECK(warnings.empty());
    }
  }
  SECTION("every key of OpenCV's calibration samples (cpp/calibration.cpp, the tutorial's camera_calibration.cpp)") {
    const fs::path f = tmp.dir / "sample_keys.yml";
    {
      cv::FileStorage out(f.string(), cv::FileStorage::WRITE);
      out << "calibration_time" << "Mon 01 Jan 2024 12:00:00 PM CET" << "nframes" << 2 << "nr_of_frames" << 2;
      out << "image_width" << 640 << "image_height" << 480 << "board_width" << 9 << "board_height" << 6;
      out << "square_size" << 25.0 << "marker_size" << 12.0 << "aspectRatio" << 1.0 << "fix_aspect_ratio" << 1.0;
      out << "flags" << 2 << "fisheye_model" << 0;
      out << "camera_matrix" << cv::Mat((cv::Mat_<double>(3, 3) << 500., 0., 320., 0., 500., 240., 0., 0., 1.));
      out << "distortion_coefficients" << cv::Mat::zeros(5, 1, CV_64F);
      out << "avg_reprojection_error" << 0.2 << "per_view_reprojection_errors" << cv::Mat::zeros(2, 1, CV_32F);
      out << "extrinsic_parameters" << cv::Mat::zeros(2, 6, CV_64F) << "image_points" << cv::Mat::zeros(2, 54, CV_32FC2);
      out << "grid_points" << cv::Mat::zeros(54, 1, CV_32FC3) << "info" << "a note";
    }
    warnings.clear();
    (void)otrack::load_camera(f, &warnings);
    CHECK(warnings.empty());
  }
  SECTION("what otrack's save_calibration and save_camera write") {
    otrack::IntrinsicsResult r;
    r.camera = otrack::CameraModel(640, 480, 500.0, 500.0, 320.0, 240.0);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(100.0, 0.0, 0.0);
    r.camera.set_T_camera_rig(T);
    r.rms_px = 0.2;
    r.views = {{"a.png", true, true, 54, 0.2, Eigen::Isometry3d::Identity()}, {"b.png", true, false, 54, 2.0, Eigen::Isometry3d::Identity()}};
    r.rejected = {{1, "b.png", "outlier"}};
    otrack::IntrinsicsOptions options;
    options.fix_aspect_ratio = true;
    for (const otrack::CalibrationBoard& board : {otrack::CalibrationBoard{otrack::Chessboard{}}, otrack::CalibrationBoard{otrack::CharucoBoard{}}}) {
      const fs::path f = tmp.dir / "calibration.yml";
      otrack::save_calibration(f, r, board, options);
      warnings.clear();
      CHECK(otrack::load_camera(f, &warnings).T_camera_rig().translation().x() == 100.0);
      CHECK(warnings.empty());
    }
    const fs::path f = tmp.dir / "camera.yml";
    otrack::save_camera(f, r.camera);
    warnings.clear();
    (void)otrack::load_camera(f, &warnings);
    CHECK(warnings.empty());
  }
}
