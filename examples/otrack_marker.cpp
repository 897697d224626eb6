// otrack-marker: writes printable ArUco markers to a PNG, each with its white quiet zone.
//
//   otrack-marker --dictionary DICT_4X4_50 --id 7 --size 50 --dpi 600 --out marker.png
//   otrack-marker --tool tool.yaml --dpi 600 --out tool_markers.png
//   otrack-marker --board 3x4 --first-id 0 --size 30 --gap 6 --dpi 300 --out board.png
//
// Print at 100 % (no "fit to page"): at the given DPI the black square is --size mm wide.
// Measure it after printing and put the measured side in the tool file.
#include <cstdio>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include <otrack/aruco/marker_image.hpp>
#include <otrack/io.hpp>

int main(int argc, char** argv) {
  CLI::App app{"otrack-marker: printable ArUco markers (PNG) with their quiet zone"};
  std::string dictionary = "DICT_4X4_50", tool_path, board, out;
  int id = 0, first_id = 0;
  double size = 50.0, dpi = 600.0, quiet = -1.0, gap = 10.0;
  app.add_option("--dictionary", dictionary, "cv::aruco predefined dictionary (DICT_4X4_50, ...)");
  app.add_option("--id", id, "marker id (single marker)");
  app.add_option("--size", size, "side of the black square, mm");
  auto* tool_opt = app.add_option("--tool", tool_path, "tool file (YAML): all of its markers on one sheet")
                       ->check(CLI::ExistingFile);
  auto* board_opt = app.add_option("--board", board, "a board of ROWSxCOLS markers with consecutive ids");
  app.add_option("--first-id", first_id, "first id of the board");
  app.add_option("--gap", gap, "white between markers (tool sheet, board), mm");
  app.add_option("--dpi", dpi, "printer dots per inch")->check(CLI::PositiveNumber);
  app.add_option("--quiet-zone", quiet, "white rim around each marker (board: around the board), mm; default one cell");
  app.add_option("--out", out, "PNG file to write")->required();
  tool_opt->excludes(board_opt);
  CLI11_PARSE(app, argc, argv);

  try {
    const auto cells_of = [](const std::string& dict) {
      return cv::aruco::getPredefinedDictionary(otrack::aruco_dictionary_id(dict))->markerSize + 2;
    };
    cv::Mat image;
    if (!tool_path.empty()) {
      const otrack::Tool tool = otrack::load_tool(tool_path);
      const double q = quiet >= 0.0 ? quiet : tool.aruco.empty() ? 0.0 : tool.aruco[0].size / cells_of(tool.aruco[0].dictionary);
      image = otrack::tool_sheet(tool, dpi, q, gap);
      for (const auto& m : tool.aruco)
        std::printf("otrack-marker: %s id %d, %.2f mm\n", m.dictionary.c_str(), m.id, m.size);
    } else if (!board.empty()) {
      int rows = 0, cols = 0;
      if (std::sscanf(board.c_str(), "%dx%d", &rows, &cols) != 2 || rows < 1 || cols < 1)
        throw std::invalid_argument("--board: expected ROWSxCOLS, e.g. 3x4, got '" + board + "'");
      const double q = quiet >= 0.0 ? quiet : size / cells_of(dictionary);
      image = otrack::board_image(dictionary, first_id, rows, cols, size, gap, dpi, q);
      std::printf("otrack-marker: board %dx%d of %s ids %d..%d, %.2f mm markers %.2f mm apart\n", rows, cols,
                  dictionary.c_str(), first_id, first_id + rows * cols - 1, size, gap);
    } else {
      const double q = quiet >= 0.0 ? quiet : size / cells_of(dictionary);
      image = otrack::marker_image(dictionary, id, size, dpi, q);
      std::printf("otrack-marker: %s id %d, %.2f mm\n", dictionary.c_str(), id, size);
    }
    if (!cv::imwrite(out, image)) throw std::runtime_error("cannot write '" + out + "'");
    std::printf("otrack-marker: wrote %s, %dx%d px = %.1f x %.1f mm at %.0f dpi (print at 100 %%)\n", out.c_str(),
                image.cols, image.rows, image.cols * 25.4 / dpi, image.rows * 25.4 / dpi, dpi);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "otrack-marker: %s\n", e.what());
    return 2;
  }
  return 0;
}
