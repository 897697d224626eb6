// The planar-marker method on real photographs: OpenCV's tutorial photographs of printed
// markers and boards, and the chessboard photographs of its sample data (Debian's
// opencv-doc). For every photograph and every predefined ArUco dictionary, each marker that
// OpenCV's default detectMarkers finds must be found by otrack's cold start (a one-marker
// tool per id) and give a pose candidate that reprojects within 1 px. The photographs come
// from unknown cameras: a nominal pinhole (focal length = image width, no distortion)
// stands in, which a real camera's four corners fit within a fraction of a pixel.
//
// No real AprilTag photograph is shipped by any Debian package we know of (opencv-doc's are
// all ArUco/ChArUco), so the AprilTag stage is tested on rendered tags only
// (test_apriltag.cpp).
#include <catch2/catch.hpp>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/aruco.hpp>
#include <opencv2/imgcodecs.hpp>

#include <otrack/aruco.hpp>

namespace {

const std::filesystem::path kDoc = OTRACK_OPENCV_DOC_DIR;

// The tutorials' images of printed markers (html/): the photographs of single markers and
// of a ChArUco board, a screenshot of a live view of a ChArUco board (15-18 px markers),
// and the rendered marker, board and ChArUco images; and the chessboard photographs of the
// sample data (examples/data/), where the default mode finds a few small "markers" in the
// pattern: otrack must find what the default mode finds there too. Left out: the tutorials'
// result images (singlemarkersaxes, -detection, -rejected, gbmarkersaxis, chaxis, chcorners,
// chocclusion), where the detections are drawn over the markers' borders.
std::vector<std::filesystem::path> photographs() {
  std::vector<std::filesystem::path> out;
  for (const char* f : {"singlemarkersoriginal.jpg", "choriginal.jpg", "screen_charuco.jpg", "markers.jpg",
                        "board.jpg", "charucoboard.jpg"})
    out.push_back(kDoc / "opencv4/html" / f);
  for (const char* f : {"board.jpg", "chessboard.png", "left01.jpg", "left02.jpg", "left03.jpg", "left04.jpg",
                        "left05.jpg", "left06.jpg", "left07.jpg", "left08.jpg", "left09.jpg", "left11.jpg",
                        "left12.jpg", "left13.jpg", "left14.jpg", "right01.jpg", "right02.jpg", "right03.jpg"})
    out.push_back(kDoc / "examples/data" / f);
  return out;
}

struct Dictionary {
  const char* name;
  int id;
};
constexpr Dictionary kDictionaries[] = {
    {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000}, {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000},
    {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000}, {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000},
    {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL}};
// The _50/_100/_250 dictionaries are the first codes of the _1000 ones: a marker found in
// DICT_6X6_250 is found in DICT_6X6_1000 with the same id, so those five cover all sixteen.

otrack::Tool one_marker_tool(const char* dictionary, int id) {
  otrack::Tool t;
  t.name = std::string(dictionary) + "/" + std::to_string(id);
  t.kind = otrack::MarkerKind::aruco;
  t.aruco.push_back({dictionary, id, 20.0, Eigen::Isometry3d::Identity()});
  return t;
}

}  // namespace

TEST_CASE("real photographs: the cold start finds every marker OpenCV's default mode finds, reprojection < 1 px") {
  int photos = 0, markers = 0, tracked = 0, ambiguous = 0;
  for (const auto& path : photographs()) {
    INFO("photograph " << path.string());
    cv::Mat image = cv::imread(path.string(), cv::IMREAD_COLOR);
    REQUIRE_FALSE(image.empty());  // opencv-doc (scripts/deps installs it)
    ++photos;
    const otrack::CameraModel camera(image.cols, image.rows, image.cols, image.cols, 0.5 * (image.cols - 1),
                                     0.5 * (image.rows - 1));
    const otrack::Frame<otrack::Bgr8> frame{otrack::ImageView<otrack::Bgr8>::from(image), {}};
    for (const Dictionary& d : kDictionaries) {
      std::vector<std::vector<cv::Point2f>> found;
      std::vector<int> ids;
      cv::aruco::detectMarkers(image, cv::aruco::getPredefinedDictionary(d.id), found, ids);
      for (std::size_t j = 0; j < ids.size(); ++j) {
        INFO(d.name << " id " << ids[j] << ", corner 0 at (" << found[j][0].x << ", " << found[j][0].y << ")");
        ++markers;
        const otrack::Tool tool = one_marker_tool(d.name, ids[j]);
        otrack::ArucoExtract extract(tool, camera);
        const otrack::MarkerObservations obs = extract.process(frame);  // no state: a cold start
        // The same marker (an id may be printed more than once): its centre where the
        // default mode's is, within a fifth of its side (the default mode's corners are
        // unrefined, otrack's refined: they may differ by a few pixels).
        Eigen::Vector2d centre = Eigen::Vector2d::Zero();
        for (const auto& c : found[j]) centre += 0.25 * Eigen::Vector2d(c.x, c.y);
        const double side = cv::norm(found[j][1] - found[j][0]);
        const otrack::MarkerCorners* same = nullptr;
        for (const auto& m : obs.markers) {
          const Eigen::Vector2d c = 0.25 * (m.corners[0] + m.corners[1] + m.corners[2] + m.corners[3]);
          if (m.id == ids[j] && (c - centre).norm() < 0.2 * side) same = &m;
        }
        REQUIRE(same != nullptr);
        otrack::MarkerObservations one;
        one.stamp = obs.stamp;
        one.markers.push_back(*same);
        otrack::PlanarPose pose(tool, camera);
        const otrack::ToolPose p = pose.process(one);
        const auto& best = pose.candidates()[0];
        REQUIRE(best.valid);
        CHECK(best.rms < 1.0);
        // A lone small marker may be ambiguous (two mirror poses): that is said, not guessed.
        CHECK((p.tracked() || p.lost_reason == otrack::LostReason::ambiguous));
        if (p.tracked()) {
          CHECK(p.rms_reprojection_px < 1.0);
          ++tracked;
        } else {
          ++ambiguous;
        }
      }
    }
  }
  std::printf("[real images] %d photographs, %d markers found by the default mode: all found by otrack, %d tracked, "
              "%d ambiguous (lone marker, no prediction)\n",
              photos, markers, tracked, ambiguous);
  CHECK(markers >= 90);  // the set is what it was meant to be
}

TEST_CASE("real photographs: ArUco 3 mode alone misses markers the default mode finds (why the cold start falls back)") {
  cv::Mat image = cv::imread((kDoc / "opencv4/html/singlemarkersoriginal.jpg").string(), cv::IMREAD_COLOR);
  REQUIRE_FALSE(image.empty());
  const otrack::CameraModel camera(image.cols, image.rows, image.cols, image.cols, 0.5 * (image.cols - 1),
                                   0.5 * (image.rows - 1));
  const otrack::Frame<otrack::Bgr8> frame{otrack::ImageView<otrack::Bgr8>::from(image), {}};
  std::vector<std::vector<cv::Point2f>> found;
  std::vector<int> ids;
  cv::aruco::detectMarkers(image, cv::aruco::getPredefinedDictionary(cv::aruco::DICT_6X6_250), found, ids);
  REQUIRE(ids.size() >= 5);
  otrack::ArucoExtractOptions aruco3_only;
  aruco3_only.full_frame = otrack::FullFrame::aruco3;
  int missed_by_aruco3 = 0;
  for (const int id : ids) {
    const otrack::Tool tool = one_marker_tool("DICT_6X6_250", id);
    otrack::ArucoExtract alone(tool, camera, aruco3_only), with_fallback(tool, camera);
    if (alone.process(frame).markers.empty()) ++missed_by_aruco3;
    CHECK(with_fallback.process(frame).markers.size() == 1);
    CHECK(with_fallback.fallback_frames() <= 1);
  }
  CHECK(missed_by_aruco3 > 0);
}
