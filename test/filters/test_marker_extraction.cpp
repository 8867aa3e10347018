// MarkerExtraction: sub-pixel accuracy against the true projections of synthetic boards (every
// pattern, both polarities, every image type), canonical order, the coarse pass on large images,
// real photos and captures (ChArUco corners against the squares' own edge lines), and the
// failures a user must be told about.
#include "stage_setup.h"
#include "test_support.h"

#include <gantrycal/filters/charuco_board.h>
#include <gantrycal/filters/marker_extraction.h>

#include <pcl/point_types.h>

#include <Eigen/Eigenvalues>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cmath>
#include <iostream>
#include <map>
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

// ------------------------------------------------------------------------------ ChArUco helpers

/// A ChArUco board as OpenCV prints it (CharucoBoard::draw, 40 texels per square) on white paper
/// (a rim of 0.75 squares), lying in the plane z = 0 of the board frame of `s` (x along
/// squares_x, y along squares_y, origin the board's top-left corner; p_sensor = s.R p + s.t), seen
/// by the pinhole camera of `s` in front of a grey table. Pixel centres at integers: pixel (u, v)
/// is the mean over 8 x 8 sub-samples at u + (i + 0.5) / 8 - 0.5 (area sampling; fewer where
/// the pixel is uniform), then blur and noise as in renderScene. `true_uv[id]`: the corners'
/// exact projections.
struct CharucoCapture {
  cv::Mat image;  // CV_8UC1
  std::vector<Eigen::Vector2d> true_uv;
};

CharucoCapture renderCharuco(const SyntheticScene& s, const Board& board) {
  const auto cv_board = makeCharucoBoard(board);
  REQUIRE(cv_board);
  constexpr int kTexelsPerSquare = 40;
  cv::Mat texture;
  cv_board->draw(cv::Size(board.squares_x * kTexelsPerSquare, board.squares_y * kTexelsPerSquare), texture, 0, 1);
  const double texels_per_mm = kTexelsPerSquare / board.square_mm;
  const double rim = 0.75 * board.square_mm;
  const double width = board.squares_x * board.square_mm, height = board.squares_y * board.square_mm;
  const double lo = 25.0, hi = 230.0, table_grey = 120.0;
  // Grey of the print at board point (x, y) mm; table grey off the paper.
  auto print = [&](double x, double y) {
    if (x < -rim || y < -rim || x > width + rim || y > height + rim) return table_grey;
    bool dark = false;
    if (x >= 0 && y >= 0 && x < width && y < height)
      dark = texture.at<std::uint8_t>(static_cast<int>(y * texels_per_mm), static_cast<int>(x * texels_per_mm)) < 128;
    if (s.light_on_dark) dark = !dark;
    return dark ? lo : hi;
  };
  // Image -> board homography of the plane z = 0: image ~ K [r1 r2 t] (x, y, 1).
  Eigen::Matrix3d K;
  K << s.f_px, 0, s.cx, 0, s.f_px, s.cy, 0, 0, 1;
  Eigen::Matrix3d P;
  P << s.R.col(0), s.R.col(1), s.t;
  const Eigen::Matrix3d board_to_image = K * P;
  const Eigen::Matrix3d image_to_board = board_to_image.inverse();
  auto toBoard = [&](double u, double v) -> Eigen::Vector2d { return (image_to_board * Eigen::Vector3d(u, v, 1.0)).hnormalized(); };

  cv::Mat img(s.height, s.width, CV_32FC1);
  for (int v = 0; v < s.height; ++v)
    for (int u = 0; u < s.width; ++u) {
      const Eigen::Vector2d c = toBoard(u, v);
      const double centre = print(c.x(), c.y());
      bool uniform = true;
      for (const double du : {-0.5, 0.5})
        for (const double dv : {-0.5, 0.5}) {
          const Eigen::Vector2d q = toBoard(u + du, v + dv);
          if (print(q.x(), q.y()) != centre) uniform = false;
        }
      double grey = centre;
      if (!uniform) {
        double acc = 0;
        for (int i = 0; i < 8; ++i)
          for (int j = 0; j < 8; ++j) {
            const Eigen::Vector2d q = toBoard(u + (i + 0.5) / 8.0 - 0.5, v + (j + 0.5) / 8.0 - 0.5);
            acc += print(q.x(), q.y());
          }
        grey = acc / 64.0;
      }
      img.at<float>(v, u) = static_cast<float>(grey);
    }
  if (s.blur_sigma_px > 0) cv::GaussianBlur(img, img, cv::Size(0, 0), s.blur_sigma_px);
  if (s.image_sigma > 0) {
    cv::RNG rng(s.seed);
    cv::Mat noise(img.size(), CV_32FC1);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, s.image_sigma);
    img += noise;
  }
  CharucoCapture out;
  img.convertTo(out.image, CV_8U);
  for (int id = 0; id < board.markerCount(); ++id)
    out.true_uv.push_back((board_to_image * board.position(id).homogeneous()).hnormalized());
  return out;
}

/// The scene of the ChArUco tests: `board` centred in view, tilted by (rx, ry, rz) deg, 400 mm away.
SyntheticScene charucoScene(const Board& board, double rx, double ry, double rz) {
  SyntheticScene s;
  s.R = rotationXYZdeg(rx, ry, rz);
  s.t = s.R * Eigen::Vector3d(-0.5 * board.squares_x * board.square_mm, -0.5 * board.squares_y * board.square_mm, 0.0) +
        Eigen::Vector3d(0.0, 0.0, 400.0);
  return s;
}

/// Mean of (found - truth) over the found corners, px.
Eigen::Vector2d meanOffset(const std::vector<Eigen::Vector2d>& found, const std::vector<Eigen::Vector2d>& truth) {
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < found.size(); ++i) sum += found[i] - truth[i];
  return sum / static_cast<double>(std::max<std::size_t>(1, found.size()));
}

/// OpenCV's own ChArUco corners (detectMarkers + interpolateCornersCharuco, default parameters),
/// by corner id.
std::map<int, Eigen::Vector2d> opencvCharuco(const cv::Mat& image, const Board& board) {
  const auto cv_board = makeCharucoBoard(board);
  std::vector<std::vector<cv::Point2f>> marker_corners;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(image, cv_board->dictionary, marker_corners, marker_ids);
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  if (!marker_ids.empty()) cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, image, cv_board, corners, ids);
  std::map<int, Eigen::Vector2d> out;
  for (std::size_t i = 0; i < ids.size(); ++i) out[ids[i]] = Eigen::Vector2d(corners[i].x, corners[i].y);
  return out;
}

/// `points` refined by OpenCV's cornerSubPix (integer pixel centres, as findChessboardCorners) on
/// `image`, half window `win` px.
std::vector<Eigen::Vector2d> cornerSubPixOf(const cv::Mat& image, const std::vector<Eigen::Vector2d>& points, int win) {
  std::vector<cv::Point2f> p;
  for (const auto& q : points) p.emplace_back(static_cast<float>(q.x()), static_cast<float>(q.y()));
  cv::Mat grey;
  if (image.channels() == 3) cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY); else grey = image;
  cv::cornerSubPix(grey, p, cv::Size(win, win), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-5));
  std::vector<Eigen::Vector2d> out;
  for (const auto& q : p) out.emplace_back(q.x, q.y);
  return out;
}

/// A chessboard corner measured without any corner detector: where the two grid lines through it
/// cross, each line fitted (total least squares) to points of the square edges on both sides of
/// the corner, between 25 % and 75 % of the way to the neighbouring corners. An edge point is the
/// 50 % crossing of the intensity profile across the edge (within +-`half_width_px`; bilinear
/// samples with pixel centres at integers), nearest to the segment; for a straight edge under a
/// point-symmetric blur it lies on the edge. `left`, `right`, `up`, `down`: the neighbouring
/// corners' approximate positions, `c` the corner's. False when an edge leaves the image.
bool edgeLineCorner(const cv::Mat& grey, const Eigen::Vector2d& c, const Eigen::Vector2d& left, const Eigen::Vector2d& right,
                    const Eigen::Vector2d& up, const Eigen::Vector2d& down, double half_width_px, Eigen::Vector2d& corner) {
  auto sample = [&](const Eigen::Vector2d& p, double& value) {
    if (!(p.x() >= 0 && p.y() >= 0 && p.x() < grey.cols - 1 && p.y() < grey.rows - 1)) return false;
    const int x0 = static_cast<int>(p.x()), y0 = static_cast<int>(p.y());
    const double a = p.x() - x0, b = p.y() - y0;
    value = (1 - a) * (1 - b) * grey.at<float>(y0, x0) + a * (1 - b) * grey.at<float>(y0, x0 + 1) +
            (1 - a) * b * grey.at<float>(y0 + 1, x0) + a * b * grey.at<float>(y0 + 1, x0 + 1);
    return true;
  };
  auto edgePoints = [&](const Eigen::Vector2d& p, const Eigen::Vector2d& q, std::vector<Eigen::Vector2d>& out) {
    const Eigen::Vector2d along = (q - p).normalized(), across(-along.y(), along.x());
    const double step = 0.05;
    const int n = static_cast<int>(half_width_px / step);
    for (int k = 0; k <= 12; ++k) {
      const Eigen::Vector2d m = p + (0.25 + 0.5 * k / 12.0) * (q - p);
      std::vector<double> profile;
      for (int i = -n; i <= n; ++i) {
        double value = 0;
        if (!sample(m + i * step * across, value)) return false;
        profile.push_back(value);
      }
      const auto [mn, mx] = std::minmax_element(profile.begin(), profile.end());
      const double mid = 0.5 * (*mn + *mx);
      double best = 1e30;
      for (std::size_t i = 0; i + 1 < profile.size(); ++i)
        if ((profile[i] - mid) * (profile[i + 1] - mid) <= 0 && profile[i] != profile[i + 1]) {
          const double t = (static_cast<double>(i) + (mid - profile[i]) / (profile[i + 1] - profile[i]) - n) * step;
          if (std::abs(t) < std::abs(best)) best = t;
        }
      if (std::abs(best) < half_width_px) out.push_back(m + best * across);
    }
    return true;
  };
  // Line a x + b y = d through points (total least squares).
  auto fitLine = [](const std::vector<Eigen::Vector2d>& pts, Eigen::Vector3d& line) {
    if (pts.size() < 10) return false;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& p : pts) mean += p / static_cast<double>(pts.size());
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (const auto& p : pts) cov += (p - mean) * (p - mean).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
    const Eigen::Vector2d normal = eig.eigenvectors().col(0);
    line = Eigen::Vector3d(normal.x(), normal.y(), -normal.dot(mean));
    return true;
  };
  std::vector<Eigen::Vector2d> row_pts, col_pts;
  if (!edgePoints(left, c, row_pts) || !edgePoints(c, right, row_pts) || !edgePoints(up, c, col_pts) ||
      !edgePoints(c, down, col_pts))
    return false;
  Eigen::Vector3d row_line, col_line;
  if (!fitLine(row_pts, row_line) || !fitLine(col_pts, col_line)) return false;
  corner = row_line.cross(col_line).hnormalized();
  return corner.allFinite();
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


// Issue 12 part 11: ChArUco corners came out (+0.48, +0.48) px from the truth. Pixel centres are
// at integers throughout (OpenCV's cornerSubPix, findChessboardCorners and projectPoints, the
// organized cloud's grid); the renderer here area-samples with that convention, so the true
// projections are exact. OpenCV's interpolateCornersCharuco (since 4.5.4) returns corners in the
// pixel-corner convention, +0.5 px; the extraction must not.
TEST_CASE("MarkerExtraction: ChArUco sub-pixel accuracy <= 0.03 px on synthetic boards, both polarities, no half-pixel offset",
          "[filters][extraction][charuco]") {
  const Board board = Board::charuco(9, 7, 20.0, 15.0, "DICT_5X5_100");  // 8 x 6 = 48 corners
  REQUIRE(board.markerCount() == 48);
  struct Case { const char* name; SyntheticScene scene; bool coarse; };
  std::vector<Case> cases;
  cases.push_back({"tilted, dark on light", charucoScene(board, 14.0, -10.0, 4.0), false});
  cases.push_back({"tilted, light on dark", charucoScene(board, -12.0, 9.0, -3.0), false});
  cases.back().scene.light_on_dark = true;
  {
    // Square to the camera, corner 0 exactly at pixel centre (400, 300): the analytic case.
    SyntheticScene s = charucoScene(board, 0.0, 0.0, 0.0);
    const Eigen::Vector2d c0 = board.position(0);
    s.t.x() = (400.0 - s.cx) * s.t.z() / s.f_px - c0.x();
    s.t.y() = (300.0 - s.cy) * s.t.z() / s.f_px - c0.y();
    cases.push_back({"square to the camera, corner 0 at (400, 300)", s, false});
  }
  {
    // 2448 x 2048: detected on the 2x coarse copy, refined at full resolution.
    SyntheticScene s = sceneWithCamera(2448, 2048, 3480.0, 1223.5, 1023.5);
    const SyntheticScene tilted = charucoScene(board, 10.0, -6.0, 2.0);
    s.R = tilted.R;
    s.t = tilted.t;
    s.blur_sigma_px = 1.0;
    cases.push_back({"2448 x 2048, coarse pass", s, true});
  }
  const bool opencv_shifts = CV_VERSION_MAJOR > 4 ||
                             (CV_VERSION_MAJOR == 4 && (CV_VERSION_MINOR > 5 || (CV_VERSION_MINOR == 5 && CV_VERSION_REVISION >= 4)));
  for (const auto& c : cases) {
    CAPTURE(c.name);
    const CharucoCapture capture = renderCharuco(c.scene, board);
    if (std::string(c.name).find("(400, 300)") != std::string::npos) {
      REQUIRE(capture.true_uv[0].x() == Approx(400.0).margin(1e-9));
      REQUIRE(capture.true_uv[0].y() == Approx(300.0).margin(1e-9));
    }
    pcl::PointCloud<PointMarker> markers;
    const auto r = extractFromPhoto(capture.image, board, markers);
    INFO(r.message);
    REQUIRE(r.ok);
    REQUIRE(markers.size() == 48);
    CHECK(r.coarse_factor == (c.coarse ? 2 : 1));
    CHECK(r.polarity == (c.scene.light_on_dark ? Polarity::light_on_dark : Polarity::dark_on_light));
    std::vector<Eigen::Vector2d> found, truth;
    for (std::size_t i = 0; i < markers.size(); ++i) {
      REQUIRE(markers[i].id == static_cast<int>(i));
      found.emplace_back(markers[i].u, markers[i].v);
      truth.push_back(capture.true_uv[i]);
    }
    const double rms = rmsPx(markers, capture.true_uv);
    const Eigen::Vector2d mean = meanOffset(found, truth);
    CHECK(rms <= 0.03);
    CHECK(std::abs(mean.x()) <= 0.01);
    CHECK(std::abs(mean.y()) <= 0.01);

    // The evidence, on the same image. cornerSubPix started at the truth stays there: the
    // renderer's convention is OpenCV's chessboard convention. OpenCV's own ChArUco corners are
    // half a pixel down-right of it (if this changes, revisit kOpenCvCharucoShiftPx in
    // marker_extraction.cpp).
    cv::Mat detector_image = capture.image;
    if (c.scene.light_on_dark) detector_image = 255 - capture.image;
    const Eigen::Vector2d subpix = meanOffset(cornerSubPixOf(capture.image, truth, c.coarse ? 6 : 3), truth);
    CHECK(subpix.norm() <= 0.02);
    if (!c.coarse) {
      const auto raw = opencvCharuco(detector_image, board);
      REQUIRE(raw.size() >= 40);
      std::vector<Eigen::Vector2d> raw_found, raw_truth;
      for (const auto& [id, uv] : raw) {
        raw_found.push_back(uv);
        raw_truth.push_back(capture.true_uv[static_cast<std::size_t>(id)]);
      }
      const Eigen::Vector2d raw_mean = meanOffset(raw_found, raw_truth);
      CHECK(raw_mean.x() == Approx(opencv_shifts ? 0.5 : 0.0).margin(0.08));
      CHECK(raw_mean.y() == Approx(opencv_shifts ? 0.5 : 0.0).margin(0.08));
      if (printFigures())
        std::cout << "FIGURE extraction charuco " << c.name << ": rms " << rms << " px, mean " << mean.transpose()
                  << " px; OpenCV interpolateCornersCharuco mean " << raw_mean.transpose() << " px; cornerSubPix from the truth "
                  << subpix.transpose() << " px\n";
    } else if (printFigures()) {
      std::cout << "FIGURE extraction charuco " << c.name << ": rms " << rms << " px, mean " << mean.transpose() << " px\n";
    }
  }
}

TEST_CASE("MarkerExtraction accepts every image type the loader gives", "[filters][extraction]") {
  SyntheticScene s;
  s.R = rotationXYZdeg(8.0, 5.0, 0.0);
  const auto capture = renderScene(s);
  pcl::PointCloud<PointMarker> reference;
  REQUIRE(extractFrom(capture, s.board, reference).ok);
  cv::Mat u16, bgr8, bgr16, bgra8, bgra16, f32;
  capture.image.convertTo(u16, CV_16U, 257.0);
  cv::cvtColor(capture.image, bgr8, cv::COLOR_GRAY2BGR);
  bgr8.convertTo(bgr16, CV_16U, 257.0);
  cv::cvtColor(capture.image, bgra8, cv::COLOR_GRAY2BGRA);
  bgra8.convertTo(bgra16, CV_16U, 257.0);
  capture.image.convertTo(f32, CV_32F, 1.0 / 255.0);
  for (const cv::Mat& image : {u16, bgr8, bgr16, bgra8, bgra16, f32}) {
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
  CHECK_THAT(r.message, Catch::Contains("unsupported image type CV_8SC1; give CV_8UC1, CV_16UC1, CV_32FC1, "
                                        "CV_8UC3, CV_16UC3, CV_8UC4 or CV_16UC4"));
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

TEST_CASE("MarkerExtraction numbers a view turned by a C axis only with setTurnedViews: the better of upright and "
          "turned then, a quarter-turned view refused as rows and cols swapped without",
          "[filters][extraction][order]") {
  // A 7 x 9 chessboard rolled by phi in the image, its centre on the optical axis. Which rendered
  // marker each numbering calls [0, 0] (0: the rendered first, 62: the rendered last): upright,
  // the column direction nearest +u; turned, nearest +v (the upright numbering turned a quarter).
  // Between 45 and 60 deg the two differ while both are accepted, which is why `sensor: auto`
  // asks for the turned numbering only where the upright one is refused (pipeline/src/runner.cpp).
  const Board board = Board::chessboard(7, 9, 20.0);
  struct Case {
    double phi_deg;
    bool upright_ok;
    int upright_first, turned_first;
  };
  for (const Case& c : {Case{-50.0, true, 0, 62}, Case{50.0, true, 0, 0}, Case{-75.0, false, -1, 62},
                        Case{75.0, false, -1, 0}, Case{10.0, true, 0, 0}}) {
    CAPTURE(c.phi_deg);
    SyntheticScene s;
    s.board = board;
    s.R = rotationXYZdeg(0.0, 0.0, c.phi_deg);
    s.t = Eigen::Vector3d(0.0, 0.0, 400.0) - s.R * Eigen::Vector3d(4 * 20.0, 3 * 20.0, 0.0);
    const auto capture = renderScene(s);
    // The rendered marker nearest the extraction's [0, 0].
    auto firstOf = [&](const pcl::PointCloud<PointMarker>& m) {
      REQUIRE(m.size() == 63);
      int best = -1;
      double d_best = 1e9;
      for (std::size_t i = 0; i < capture.true_uv.size(); ++i) {
        const double d = (Eigen::Vector2d(m[0].u, m[0].v) - capture.true_uv[i]).norm();
        if (d < d_best) {
          d_best = d;
          best = static_cast<int>(i);
        }
      }
      CHECK(d_best < 0.2);
      return best;
    };
    for (const bool turned : {false, true}) {
      CAPTURE(turned);
      MarkerExtraction<pcl::PointXYZ> ext;
      setInputs(ext, capture.cloud, capture.image, board);
      ext.setTurnedViews(turned);
      pcl::PointCloud<PointMarker> markers;
      const auto r = ext.extract(markers);
      if (!turned && !c.upright_ok) {
        CHECK_FALSE(r.ok);
        CHECK(r.board_definition_wrong);
        CHECK_THAT(r.message, Catch::Contains("swap rows and cols"));
        continue;
      }
      REQUIRE(r.ok);
      CHECK(firstOf(markers) == (turned ? c.turned_first : c.upright_first));
    }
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

TEST_CASE("MarkerExtraction searches the regions given first, then the whole image", "[filters][extraction]") {
  SyntheticScene s;
  const auto capture = renderScene(s);
  std::vector<cv::Point2f> region;
  for (const std::size_t i : {std::size_t{0}, std::size_t{8}, std::size_t{62}, std::size_t{54}})
    region.emplace_back(static_cast<float>(capture.true_uv[i].x()), static_cast<float>(capture.true_uv[i].y()));
  const std::vector<cv::Point2f> elsewhere{{0, 0}, {100, 0}, {100, 100}, {0, 100}};
  MarkerExtraction<pcl::PointXYZ> ext;
  setInputs(ext, capture.cloud, capture.image, s.board);
  pcl::PointCloud<PointMarker> markers;
  // The board found (in region `in`, 0: the whole image) after `searched` searches, as precisely
  // as without regions.
  const auto checkFound = [&](int in, int searched) {
    const auto r = ext.extract(markers);
    REQUIRE(r.ok);
    CHECK(r.found_in_region == in);
    CHECK(r.areas_searched == searched);
    CHECK(rmsPx(markers, capture.true_uv) <= 0.03);
  };
  SECTION("the board in the first region: one search") {
    ext.setBoardRegion(region);
    ext.setRegionMarginPx(60);
    checkFound(1, 1);
  }
  SECTION("the board in the second region (the first is a nearer plane elsewhere)") {
    ext.setBoardRegions({elsewhere, region});
    ext.setRegionMarginPx(60);
    checkFound(2, 2);
  }
  SECTION("the board in no region: the whole image") {
    ext.setBoardRegions({elsewhere});
    ext.setRegionMarginPx(0);
    checkFound(0, 2);
  }
  SECTION("the regions only, when asked: nothing to find there, and the message says what was searched") {
    ext.setBoardRegions({elsewhere, {{120, 0}, {200, 0}, {200, 80}}});
    ext.setRegionMarginPx(0);
    ext.setSearchWholeImage(false);
    const auto r = ext.extract(markers);
    CHECK_FALSE(r.ok);
    CHECK(r.found_in_region == -1);
    CHECK(r.areas_searched == 2);
    CHECK_THAT(r.message, Catch::Contains("searched 2 candidate regions"));
  }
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

namespace {

/// A photo as 8-bit grey and as float grey.
void toGrey(const cv::Mat& photo, cv::Mat& grey8, cv::Mat& grey32) {
  if (photo.channels() == 3) cv::cvtColor(photo, grey8, cv::COLOR_BGR2GRAY); else grey8 = photo;
  grey8.convertTo(grey32, CV_32F);
}

}  // namespace

TEST_CASE("MarkerExtraction on ChArUco photos (5 x 7 squares, DICT_6X6_250): corners where the squares' edge lines cross",
          "[filters][extraction][real][charuco]") {
  // Evidence independent of our simulator and of our refinement (issue 12 part 11): on a real
  // photo each ChArUco corner is a chessboard corner of the board's squares, so it lies where the
  // edge lines of its squares cross (edgeLineCorner: no corner detector, pixel centres at
  // integers). Against that, and against OpenCV's cornerSubPix and a homography of the board
  // fitted to cornerSubPix's corners, our corners must agree to 0.1 px on average, and OpenCV's
  // own interpolateCornersCharuco shows the half pixel (> 0.35 px) that the extraction once
  // returned. Our chessboard path on OpenCV's chessboard photos meets the same measure.
  GANTRYCAL_REQUIRE_REAL_DATA("charuco_images/charuco_unobscured.jpg");
  {
    const Board board = Board::charuco(5, 7, 40.0, 30.0, "DICT_6X6_250");
    const int per_row = board.squares_x - 1, rows = board.squares_y - 1;
    int measured = 0;
    for (const auto& [name, least] : {std::pair<const char*, int>{"charuco_unobscured.jpg", 8}, {"charuco_obscured.jpg", 4}}) {
      CAPTURE(name);
      const cv::Mat photo = readRealImage(std::string("charuco_images/") + name);
      cv::Mat grey8, grey;
      toGrey(photo, grey8, grey);
      pcl::PointCloud<PointMarker> markers;
      const auto r = extractFromPhoto(photo, board, markers);
      REQUIRE(r.ok);
      std::map<int, Eigen::Vector2d> ours;
      for (const auto& m : markers) ours[m.id] = Eigen::Vector2d(m.u, m.v);
      const auto raw = opencvCharuco(grey8, board);

      // (a) the edge lines of the squares.
      std::vector<Eigen::Vector2d> ours_at, raw_at, edge_for_ours, edge_for_raw;
      double worst = 0;
      for (const auto& [id, uv] : ours) {
        const int x = id % per_row, y = id / per_row;
        auto at = [&](int xx, int yy) -> const Eigen::Vector2d* {
          if (xx < 0 || yy < 0 || xx >= per_row || yy >= rows) return nullptr;
          const auto it = ours.find(yy * per_row + xx);
          return it == ours.end() ? nullptr : &it->second;
        };
        const auto *l = at(x - 1, y), *rt = at(x + 1, y), *u = at(x, y - 1), *d = at(x, y + 1);
        if (!l || !rt || !u || !d) continue;
        const double square_px = 0.25 * ((*l - uv).norm() + (*rt - uv).norm() + (*u - uv).norm() + (*d - uv).norm());
        Eigen::Vector2d edge;
        // Profiles within +-0.1 square: inside the white rim (0.125 square) around the markers.
        if (!edgeLineCorner(grey, uv, *l, *rt, *u, *d, 0.1 * square_px, edge)) continue;
        ours_at.push_back(uv);
        edge_for_ours.push_back(edge);
        worst = std::max(worst, (uv - edge).norm());
        if (raw.count(id)) {
          raw_at.push_back(raw.at(id));
          edge_for_raw.push_back(edge);
        }
      }
      CHECK(static_cast<int>(ours_at.size()) >= least);
      measured += static_cast<int>(ours_at.size());
      const Eigen::Vector2d ours_vs_edge = meanOffset(ours_at, edge_for_ours);
      const Eigen::Vector2d raw_vs_edge = meanOffset(raw_at, edge_for_raw);
      CHECK(std::abs(ours_vs_edge.x()) <= 0.1);
      CHECK(std::abs(ours_vs_edge.y()) <= 0.1);
      CHECK(worst <= 0.3);
      REQUIRE(raw_at.size() == ours_at.size());
      CHECK(raw_vs_edge.x() > 0.35);
      CHECK(raw_vs_edge.y() > 0.35);

      // (b) OpenCV's cornerSubPix (the chessboard detector's refinement) from our corners, and
      // (c) a homography of the board fitted to those: our corners' mean residual against it.
      std::vector<Eigen::Vector2d> all_ours, all_raw;
      std::vector<cv::Point2f> board_mm, raw_board_mm;
      for (const auto& [id, uv] : ours) {
        all_ours.push_back(uv);
        const Eigen::Vector2d b = board.position(id);
        board_mm.emplace_back(static_cast<float>(b.x()), static_cast<float>(b.y()));
      }
      const auto subpix = cornerSubPixOf(grey8, all_ours, 4);
      const Eigen::Vector2d ours_vs_subpix = meanOffset(all_ours, subpix);
      CHECK(std::abs(ours_vs_subpix.x()) <= 0.1);
      CHECK(std::abs(ours_vs_subpix.y()) <= 0.1);
      std::vector<cv::Point2f> subpix_cv;
      for (const auto& p : subpix) subpix_cv.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
      const cv::Mat h = cv::findHomography(board_mm, subpix_cv, 0);
      REQUIRE(!h.empty());
      Eigen::Matrix3d H;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) H(i, j) = h.at<double>(i, j);
      std::vector<Eigen::Vector2d> predicted, raw_found, raw_predicted;
      double ss = 0;
      for (const auto& [id, uv] : ours) {
        predicted.push_back((H * board.position(id).homogeneous()).hnormalized());
        ss += (uv - predicted.back()).squaredNorm();
        if (raw.count(id)) {
          raw_found.push_back(raw.at(id));
          raw_predicted.push_back(predicted.back());
        }
      }
      const double homography_rms = std::sqrt(ss / static_cast<double>(predicted.size()));
      const Eigen::Vector2d ours_vs_h = meanOffset(all_ours, predicted);
      const Eigen::Vector2d raw_vs_h = meanOffset(raw_found, raw_predicted);
      CHECK(std::abs(ours_vs_h.x()) <= 0.1);
      CHECK(std::abs(ours_vs_h.y()) <= 0.1);
      CHECK(homography_rms <= 0.5);
      CHECK(raw_vs_h.x() > 0.35);
      CHECK(raw_vs_h.y() > 0.35);
      if (printFigures())
        std::cout << "FIGURE charuco photo " << name << ": " << ours_at.size() << " corners with 4 neighbours; ours - edge lines "
                  << ours_vs_edge.transpose() << " px (worst " << worst << "), OpenCV interpolateCornersCharuco - edge lines "
                  << raw_vs_edge.transpose() << " px; " << all_ours.size() << " corners: ours - cornerSubPix "
                  << ours_vs_subpix.transpose() << " px, ours - homography of cornerSubPix's " << ours_vs_h.transpose()
                  << " px (rms " << homography_rms << "), OpenCV's - that homography " << raw_vs_h.transpose() << " px\n";
    }
    CHECK(measured >= 12);
  }
}

TEST_CASE("MarkerExtraction on OpenCV's chessboard photos: corners where the squares' edge lines cross, the ChArUco "
          "photos' measure",
          "[filters][extraction][real][charuco]") {
  GANTRYCAL_REQUIRE_REAL_DATA("opencv_chessboards/left01.jpg");
  {
    for (const char* name : {"left01.jpg", "left06.jpg", "left12.jpg"}) {
      CAPTURE(name);
      const cv::Mat photo = readRealImage(std::string("opencv_chessboards/") + name);
      cv::Mat grey8, grey;
      toGrey(photo, grey8, grey);
      pcl::PointCloud<PointMarker> markers;
      Board board = Board::chessboard(6, 9, 25.0);
      auto r = extractFromPhoto(photo, board, markers);
      if (!r.ok && r.board_definition_wrong) {
        board = Board::chessboard(9, 6, 25.0);
        r = extractFromPhoto(photo, board, markers);
      }
      REQUIRE(r.ok);
      auto at = [&](int row, int col) { return Eigen::Vector2d(markers[static_cast<std::size_t>(row * board.cols + col)].u,
                                                               markers[static_cast<std::size_t>(row * board.cols + col)].v); };
      std::vector<Eigen::Vector2d> found, edges;
      for (int row = 1; row + 1 < board.rows; ++row)
        for (int col = 1; col + 1 < board.cols; ++col) {
          const Eigen::Vector2d c = at(row, col);
          const double square_px = 0.5 * ((at(row, col + 1) - at(row, col - 1)).norm() + (at(row + 1, col) - at(row - 1, col)).norm()) / 2.0;
          Eigen::Vector2d edge;
          if (!edgeLineCorner(grey, c, at(row, col - 1), at(row, col + 1), at(row - 1, col), at(row + 1, col), 0.25 * square_px, edge))
            continue;
          found.push_back(c);
          edges.push_back(edge);
        }
      CHECK(found.size() >= 20);
      // 0.15 px: these webcam photos are strongly distorted and JPEG-compressed (left06.jpg
      // measures 0.09 px along u); still a third of the half pixel.
      const Eigen::Vector2d mean = meanOffset(found, edges);
      CHECK(std::abs(mean.x()) <= 0.15);
      CHECK(std::abs(mean.y()) <= 0.15);
      if (printFigures())
        std::cout << "FIGURE chessboard photo " << name << ": " << found.size() << " inner corners, ours - edge lines "
                  << mean.transpose() << " px\n";
    }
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
