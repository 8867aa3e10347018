// MarkerExtraction: sub-pixel accuracy against the true projections of synthetic boards (all
// patterns but ChArUco, both polarities, every image type), canonical order, the coarse pass on
// large images, real photos and captures, and the failures a user must be told about.
#include "stage_setup.h"
#include "test_support.h"

#include <gantrycal/filters/marker_extraction.h>

#include <pcl/point_types.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <string>

using gantrycal::calib::Board;
using gantrycal::calib::Polarity;
using namespace gantrycal::filters;
using namespace gantrycal::test;  // the stage-test helpers: stage_setup.h, synthetic_board.h, test_support.h

namespace {
double rmsPx(const pcl::PointCloud<PointMarker>& m, const std::vector<Eigen::Vector2d>& truth) {
  double ss = 0;
  for (std::size_t i = 0; i < m.size(); ++i)
    ss += (Eigen::Vector2d(m[i].u, m[i].v) - truth[static_cast<std::size_t>(m[i].id)]).squaredNorm();
  return std::sqrt(ss / static_cast<double>(m.size()));
}

/// Gives `ext` the cloud, the image and the board it works on.
void setInputs(MarkerExtraction<pcl::PointXYZ>& ext, const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud,
               const cv::Mat& image, const Board& board) {
  ext.setInputCloud(cloud);
  ext.setInputImage(image);
  ext.setBoard(board);
}

/// Runs `ext` into `markers`, checks that it fails, and returns what it says.
std::string failureOf(MarkerExtraction<pcl::PointXYZ>& ext, pcl::PointCloud<PointMarker>& markers) {
  const auto r = ext.extract(markers);
  CHECK_FALSE(r.ok);
  return r.message;
}
}  // namespace

TEST_CASE("MarkerExtraction: sub-pixel accuracy <= 0.03 px on synthetic boards, both polarities",
          "[filters][extraction]") {
  struct Case { const char* name; Board board; };
  const Case cases[] = {{"chessboard", Board::chessboard(7, 9, 20.0)},
                        {"circles", Board::circles(7, 9, 20.0)},
                        {"asymmetric_circles", Board::asymmetricCircles(7, 9, 24.0)}};
  for (const auto& c : cases) {
    for (const bool light_on_dark : {false, true}) {
      CAPTURE(c.name, light_on_dark);
      SyntheticScene s;
      s.board = c.board;
      s.light_on_dark = light_on_dark;
      s.R = rotationXYZdeg(14.0, -10.0, 4.0);
      s.t = Eigen::Vector3d(-85.0, -55.0, 400.0);
      const auto capture = renderScene(s);
      pcl::PointCloud<PointMarker> markers;
      const auto t0 = std::chrono::steady_clock::now();
      const auto r = extractFrom(capture, c.board, markers);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      REQUIRE(r.ok);
      REQUIRE(markers.size() == 63);
      // The print as rendered, for chessboards too (the inverted search finds a light-on-dark one).
      CHECK(r.polarity == (light_on_dark ? Polarity::light_on_dark : Polarity::dark_on_light));
      for (std::size_t i = 0; i < markers.size(); ++i) {
        REQUIRE(markers[i].id == static_cast<int>(i));  // canonical order = as rendered
        REQUIRE(markers[i].row * 9 + markers[i].col == markers[i].id);
        REQUIRE(markers[i].markerStatus() == gantrycal::filters::MarkerStatus::not_measured);
      }
      const double rms = rmsPx(markers, capture.true_uv);
      CHECK(rms <= 0.03);
      if (printFigures())
        std::cout << "FIGURE extraction " << c.name << (light_on_dark ? " light_on_dark" : " dark_on_light")
                  << " rms " << rms << " px, " << seconds << " s\n";
    }
  }
}

TEST_CASE("MarkerExtraction accepts every image type the loader gives", "[filters][extraction]") {
  SyntheticScene s;
  s.R = rotationXYZdeg(8.0, 5.0, 0.0);
  const auto capture = renderScene(s);
  pcl::PointCloud<PointMarker> reference;
  REQUIRE(extractFrom(capture, s.board, reference).ok);
  cv::Mat u16, bgr8, bgr16, f32;
  capture.image.convertTo(u16, CV_16U, 257.0);
  cv::cvtColor(capture.image, bgr8, cv::COLOR_GRAY2BGR);
  bgr8.convertTo(bgr16, CV_16U, 257.0);
  capture.image.convertTo(f32, CV_32F, 1.0 / 255.0);
  for (const cv::Mat& image : {u16, bgr8, bgr16, f32}) {
    CAPTURE(cv::typeToString(image.type()));
    pcl::PointCloud<PointMarker> markers;
    REQUIRE(extractFrom(capture, s.board, markers, image).ok);
    REQUIRE(markers.size() == reference.size());
    for (std::size_t i = 0; i < markers.size(); ++i) {
      CHECK(markers[i].u == Approx(reference[i].u).margin(0.01));
      CHECK(markers[i].v == Approx(reference[i].v).margin(0.01));
    }
  }
  pcl::PointCloud<PointMarker> markers;
  cv::Mat s8(capture.image.size(), CV_8SC1, cv::Scalar(0));
  const auto r = extractFrom(capture, s.board, markers, s8);
  CHECK_FALSE(r.ok);
  CHECK_THAT(r.message, Catch::Contains("unsupported image type"));
}

TEST_CASE("MarkerExtraction orders markers canonically: [0, 0] top-left, stable under translation",
          "[filters][extraction][order]") {
  for (const auto& board : {Board::chessboard(7, 9, 20.0), Board::circles(7, 9, 20.0),
                            Board::asymmetricCircles(7, 9, 24.0)}) {
    CAPTURE(gantrycal::calib::toString(board.pattern));
    // Board upside down in the image (rolled 180 deg): OpenCV's order and the rendered order differ;
    // the canonical [0, 0] is still the top-left marker as seen.
    SyntheticScene s;
    s.board = board;
    s.R = rotationXYZdeg(5.0, 3.0, 180.0);
    s.t = Eigen::Vector3d(85.0, 60.0, 400.0);
    const auto capture = renderScene(s);
    pcl::PointCloud<PointMarker> markers;
    REQUIRE(extractFrom(capture, board, markers).ok);
    REQUIRE(markers.size() == 63);
    // Column index grows along +u, row index along +v.
    CHECK(markers[1].u > markers[0].u);
    CHECK(markers[static_cast<std::size_t>(2 * board.cols)].v > markers[0].v);
    CHECK(markers[0].u + markers[0].v < markers[62].u + markers[62].v);
    // The marker at canonical [r, c] is the rendered marker [rows-1-r, cols-1-c].
    double worst = 0;
    for (const auto& m : markers) {
      const std::size_t truth = static_cast<std::size_t>((board.rows - 1 - m.row) * board.cols + (board.cols - 1 - m.col));
      worst = std::max(worst, (Eigen::Vector2d(m.u, m.v) - capture.true_uv[truth]).norm());
    }
    CHECK(worst < 0.1);

    // Translation-only robot: a second capture with the board elsewhere keeps each index on the
    // same physical marker.
    SyntheticScene moved = s;
    moved.t += Eigen::Vector3d(-30.0, 25.0, 40.0);
    const auto capture2 = renderScene(moved);
    pcl::PointCloud<PointMarker> markers2;
    REQUIRE(extractFrom(capture2, board, markers2).ok);
    double worst2 = 0;
    for (const auto& m : markers2) {
      const std::size_t truth = static_cast<std::size_t>((board.rows - 1 - m.row) * board.cols + (board.cols - 1 - m.col));
      worst2 = std::max(worst2, (Eigen::Vector2d(m.u, m.v) - capture2.true_uv[truth]).norm());
    }
    CHECK(worst2 < 0.1);
  }
}

TEST_CASE("MarkerExtraction on a large image: coarse pass plus full-resolution refinement", "[filters][extraction]") {
  for (const auto& board : {Board::chessboard(7, 9, 20.0), Board::circles(7, 9, 20.0)}) {
    CAPTURE(gantrycal::calib::toString(board.pattern));
    SyntheticScene s = sceneWithCamera(2448, 2048, 3480.0, 1223.5, 1023.5);  // 0.115 mm per px at 400 mm
    s.board = board;
    s.R = rotationXYZdeg(10.0, -6.0, 2.0);
    s.blur_sigma_px = 1.0;
    const auto capture = renderScene(s);
    MarkerExtraction<pcl::PointXYZ> ext;
    setInputs(ext, capture.cloud, capture.image, board);
    pcl::PointCloud<PointMarker> markers;
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = ext.extract(markers);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    REQUIRE(r.ok);
    CHECK(r.coarse_factor == 2);
    const double rms = rmsPx(markers, capture.true_uv);
    CHECK(rms <= 0.03);
    if (printFigures())
      std::cout << "FIGURE extraction 2448x2048 " << gantrycal::calib::toString(board.pattern) << " rms " << rms << " px, "
                << seconds << " s\n";
  }
}

TEST_CASE("MarkerExtraction searches only the board region when given one", "[filters][extraction]") {
  SyntheticScene s;
  const auto capture = renderScene(s);
  std::vector<cv::Point2f> region;
  for (const std::size_t i : {std::size_t{0}, std::size_t{8}, std::size_t{62}, std::size_t{54}})
    region.emplace_back(static_cast<float>(capture.true_uv[i].x()), static_cast<float>(capture.true_uv[i].y()));
  MarkerExtraction<pcl::PointXYZ> ext;
  setInputs(ext, capture.cloud, capture.image, s.board);
  ext.setBoardRegion(region);
  ext.setRegionMarginPx(60);
  pcl::PointCloud<PointMarker> markers;
  REQUIRE(ext.extract(markers).ok);
  CHECK(rmsPx(markers, capture.true_uv) <= 0.03);
  // A region away from the board: nothing to find there.
  ext.setBoardRegion({{0, 0}, {100, 0}, {100, 100}, {0, 100}});
  ext.setRegionMarginPx(0);
  CHECK_FALSE(ext.extract(markers).ok);
}

TEST_CASE("MarkerExtraction failures name the capture and say what to check", "[filters][extraction][failure]") {
  // 640 x 512: the failure paths search the whole image
  const SyntheticScene s = sceneWithCamera(640, 512, 870.0, 319.5, 255.5);
  const auto capture = renderScene(s);
  MarkerExtraction<pcl::PointXYZ> ext;
  ext.setCaptureName("x_plus_60");
  pcl::PointCloud<PointMarker> markers;
  SECTION("no image") {
    ext.setInputCloud(capture.cloud);
    ext.setBoard(s.board);
    CHECK_THAT(failureOf(ext, markers), Catch::Contains("setInputImage"));
  }
  SECTION("unorganized cloud") {
    pcl::PointCloud<pcl::PointXYZ>::Ptr flat(new pcl::PointCloud<pcl::PointXYZ>);
    flat->resize(100);
    setInputs(ext, flat, capture.image, s.board);
    CHECK_THAT(failureOf(ext, markers), Catch::Contains("MarkerExtraction") && Catch::Contains("not organized"));
  }
  SECTION("image not aligned with the cloud") {
    setInputs(ext, capture.cloud, cv::Mat(100, 100, CV_8UC1, cv::Scalar(0)), s.board);
    CHECK_THAT(ext.extract(markers).message, Catch::Contains("pixel-aligned"));
  }
  SECTION("no board in the image") {
    // A textured image without a board (small: OpenCV's fallback detector searches it all).
    cv::Mat blank(512, 640, CV_8UC1, cv::Scalar(128));
    cv::randn(blank, 128, 20);
    setInputs(ext, emptyCloud(640, 512), blank, s.board);
    const std::string message = failureOf(ext, markers);
    CHECK(markers.empty());
    CHECK_THAT(message, Catch::Contains("capture 'x_plus_60'") && Catch::Contains("not found"));
  }
  SECTION("board cut off by the image border") {
    SyntheticScene cut = s;
    cut.t.x() = -220.0;  // the left columns fall outside the image
    const auto c2 = renderScene(cut);
    setInputs(ext, c2.cloud, c2.image, s.board);
    CHECK_THAT(failureOf(ext, markers), Catch::Contains("capture 'x_plus_60'") && Catch::Contains("whole board is in view"));
  }
  SECTION("wrong pattern size") {
    setInputs(ext, capture.cloud, capture.image, Board::chessboard(6, 8, 20.0));
    CHECK_THAT(failureOf(ext, markers), Catch::Contains("6 x 8"));
  }
  SECTION("invalid board description") {
    setInputs(ext, capture.cloud, capture.image, Board::circles(1, 9, 20.0));
    CHECK_THAT(ext.extract(markers).message, Catch::Contains("rows >= 2"));
    ext.setBoard(Board::charuco(5, 7, 30.0, 22.0, "DICT_NOPE"));
    CHECK_THAT(ext.extract(markers).message, Catch::Contains("unknown ArUco dictionary"));
  }
}

TEST_CASE("MarkerExtraction on OpenCV's chessboard photos: all 54 corners in all 13", "[filters][extraction][real]") {
  GANTRYCAL_REQUIRE_REAL_DATA("opencv_chessboards/left01.jpg");
  int photos = 0;
  int turned = 0;
  for (const int n : {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14}) {
    char name[32];
    std::snprintf(name, sizeof name, "left%02d.jpg", n);
    CAPTURE(name);
    const cv::Mat photo = readRealImage(std::string("opencv_chessboards/") + name);
    pcl::PointCloud<PointMarker> markers;
    auto r = extractFromPhoto(photo, Board::chessboard(6, 9, 25.0), markers);
    const bool is_turned = !r.ok;
    if (is_turned) {
      // Some photos hold the board turned by ~90 deg: the image shows 9 rows of 6 corners. The
      // spec numbers markers as the image shows them, so 6 x 9 is a wrong declaration there, and
      // the refusal must name the fix (issue 12, part 4) -- which must then work.
      CHECK(r.board_definition_wrong);
      CHECK_THAT(r.message, Catch::Contains("swap rows and cols") && Catch::Contains("rows: 9, cols: 6"));
      r = extractFromPhoto(photo, Board::chessboard(9, 6, 25.0), markers);
      ++turned;
    }
    REQUIRE(r.ok);
    CHECK(markers.size() == 54);
    for (std::size_t i = 1; i < markers.size(); ++i)
      CHECK(std::hypot(markers[i].u - markers[i - 1].u, markers[i].v - markers[i - 1].v) > 5.0);
    // Column index grows along image +u, row index along +v (spec: marker order).
    const int cols = is_turned ? 6 : 9;
    const PointMarker& first = markers[0];
    const PointMarker& along_row = markers[static_cast<std::size_t>(cols - 1)];
    const PointMarker& down_col = markers[static_cast<std::size_t>(cols)];
    CHECK(along_row.u - first.u > std::abs(along_row.v - first.v));
    CHECK(down_col.v - first.v > 0.0);
    // 6 + 9 is odd: the square outside [0, 0] shows the board's orientation, in real light too.
    CHECK(r.corner_square != gantrycal::filters::SquareShade::unknown);
    if (printFigures()) std::cout << "FIGURE chessboard " << name << " corner square " << toString(r.corner_square) << "\n";
    ++photos;
  }
  CHECK(photos == 13);
  CHECK(turned >= 1);  // left02.jpg, at least, holds the board turned
}

TEST_CASE("MarkerExtraction on ChArUco photos: at least the corners OpenCV finds, partly hidden boards too",
          "[filters][extraction][real]") {
  GANTRYCAL_REQUIRE_REAL_DATA("charuco_images/charuco_unobscured.jpg");
  const std::pair<const char*, int> expected[] = {
      {"charuco_unobscured.jpg", 24}, {"charuco_obscured.jpg", 17}, {"charuco_one_corner.jpg", 1}};
  for (const auto& [name, corners] : expected) {
    CAPTURE(name);
    pcl::PointCloud<PointMarker> markers;
    const auto r = extractFromPhoto(readRealImage(std::string("charuco_images/") + name),
                                    Board::charuco(5, 7, 40.0, 30.0, "DICT_6X6_250"), markers);
    REQUIRE(r.ok);
    CHECK(static_cast<int>(markers.size()) >= corners);
    for (std::size_t i = 0; i < markers.size(); ++i) {
      CHECK(markers[i].id >= 0);
      CHECK(markers[i].id < 24);
      if (i > 0) CHECK(markers[i].id > markers[i - 1].id);
    }
    if (printFigures()) std::cout << "FIGURE charuco " << name << " corners " << markers.size() << "\n";
  }
}

TEST_CASE("MarkerExtraction on real structured-light images: white circles on black, 77 in each",
          "[filters][extraction][real]") {
  GANTRYCAL_REQUIRE_REAL_DATA("open3dv_eye_to_hand/pos0.bmp");
  for (const char* name : {"pos0", "pos1", "pos2"}) {
    CAPTURE(name);
    pcl::PointCloud<PointMarker> markers;
    const auto r = extractFromPhoto(gantrycal::test::open3dv::image(name), gantrycal::test::open3dv::board(), markers);
    REQUIRE(r.ok);
    CHECK(markers.size() == 77);
    CHECK(r.polarity == Polarity::light_on_dark);
    CHECK(markers[1].u > markers[0].u);
    CHECK(markers[14].v > markers[0].v);
    CHECK(r.homography_rms_px < 1.0);
    if (printFigures()) std::cout << "FIGURE real " << name << " homography rms " << r.homography_rms_px << " px\n";
  }
}

TEST_CASE("MarkerExtraction's orientation cue: the square outside [0, 0] changes shade when the board turns 180 deg",
          "[filters][extraction][orientation]") {
  using gantrycal::filters::SquareShade;
  auto scene = [](const Board& board, bool turned, bool light_on_dark = false) {
    SyntheticScene s = sceneWithCamera(640, 512, 870.0, 319.5, 255.5);
    s.board = board;
    s.light_on_dark = light_on_dark;
    // The grid centred in view; turned: rolled 180 deg about the board normal (its [0, 0] at the
    // other end of the grid, in the same place).
    const double w = (board.cols - 1) * board.spacing_mm, h = (board.rows - 1) * board.spacing_mm;
    s.R = rotationXYZdeg(5.0, 3.0, turned ? 180.0 : 0.0);
    s.t = s.R * Eigen::Vector3d(-0.5 * w, -0.5 * h, 0.0) + Eigen::Vector3d(0.0, 0.0, 400.0);
    return renderScene(s);
  };
  auto cue = [](const gantrycal::test::SyntheticCapture& c, const Board& b, const cv::Mat& image = {}) {
    pcl::PointCloud<PointMarker> markers;
    const auto r = extractFrom(c, b, markers, image);
    REQUIRE(r.ok);
    return r.corner_square;
  };

  // 7 x 8 inner corners (rows + cols odd): the board's corner squares differ. As rendered
  // (test_synthetic_board.h) the square outside [0, 0] is dark; turned, the one outside the
  // other end is light.
  const Board odd = Board::chessboard(7, 8, 20.0);
  const auto upright = scene(odd, false);
  CHECK(cue(upright, odd) == SquareShade::dark);
  CHECK(cue(scene(odd, true), odd) == SquareShade::light);
  // The same capture's image turned 180 deg (a camera's ReverseX + ReverseY) shows it too.
  cv::Mat rotated;
  cv::rotate(upright.image, rotated, cv::ROTATE_180);
  CHECK(cue(upright, odd, rotated) == SquareShade::light);
  // The cue is the print's shade, not the detector's polarity: light on dark inverts it.
  CHECK(cue(scene(odd, false, true), odd) == SquareShade::light);
  // 16-bit, with vignetting-like uneven light: each corner compares only its own four squares.
  cv::Mat u16;
  upright.image.convertTo(u16, CV_16U, 257.0);
  for (int v = 0; v < u16.rows; ++v)
    for (int u = 0; u < u16.cols; ++u)
      u16.at<std::uint16_t>(v, u) = static_cast<std::uint16_t>(u16.at<std::uint16_t>(v, u) * (0.5 + 0.5 * u / u16.cols));
  CHECK(cue(upright, odd, u16) == SquareShade::dark);

  // 7 x 9 (rows + cols even): both corner squares are dark, a turn does not show.
  const Board even = Board::chessboard(7, 9, 20.0);
  CHECK(cue(scene(even, false), even) == SquareShade::dark);
  CHECK(cue(scene(even, true), even) == SquareShade::dark);

  // Circle grids have no such cue; an asymmetric grid with an odd number of rows shows a turn
  // by its row shift instead.
  const Board circles = Board::circles(7, 8, 20.0);
  CHECK(cue(scene(circles, false), circles) == SquareShade::unknown);
  const Board asym = Board::asymmetricCircles(7, 6, 30.0);
  pcl::PointCloud<PointMarker> m1, m2;
  const auto a1 = extractFrom(scene(asym, false), asym, m1);
  const auto a2 = extractFrom(scene(asym, true), asym, m2);
  REQUIRE(a1.ok);
  REQUIRE(a2.ok);
  CHECK(a1.corner_square == SquareShade::unknown);
  CHECK(a1.row_shift_sign == -a2.row_shift_sign);
  CHECK(gantrycal::filters::toString(SquareShade::light) == "light");
}
