// The board-orientation check: the grid axes fitted in each capture's sensor frame agree under a
// translation-only robot, and a capture numbered from a turned or mirrored image is told apart
// (turned 180 deg, mirrored either way, turned by 90 deg), while measurement noise, a partial
// view and missing markers pass; too few or collinear markers say why the axes are unknown.
#include "gantrycal/calib/common/board_consistency.h"

#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <functional>
#include <limits>
#include <random>

using namespace gantrycal::calib;

namespace {

constexpr int kRows = 7, kCols = 9;
constexpr double kSpacing = 15.0;

/// sensor_R_board of a board ~400 mm in front of a sensor tilted a few degrees.
Eigen::Matrix3d boardRotation() {
  return (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(3.1, Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()))
      .toRotationMatrix();
}

/// The markers of one capture: physical marker [pr, pc] at sensor_R_board * its board position
/// + origin (+ noise), labelled [r, c] = label(pr, pc) as a capture's own numbering would.
std::vector<BoardMarkerPosition> capture(const Eigen::Vector3d& origin,
                                         const std::function<std::pair<int, int>(int, int)>& label,
                                         double noise_mm = 0.0, unsigned seed = 1, int rows = kRows,
                                         int cols = kCols, const Eigen::Matrix3d& r = boardRotation()) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise_mm > 0 ? noise_mm : 1.0);
  std::vector<BoardMarkerPosition> out;
  for (int pr = 0; pr < rows; ++pr)
    for (int pc = 0; pc < cols; ++pc) {
      const auto [lr, lc] = label(pr, pc);
      BoardMarkerPosition m;
      m.board_mm = Eigen::Vector2d(lc * kSpacing, lr * kSpacing);
      m.sensor_mm = r * Eigen::Vector3d(pc * kSpacing, pr * kSpacing, 0.0) + origin;
      if (noise_mm > 0) m.sensor_mm += Eigen::Vector3d(n(rng), n(rng), n(rng));
      out.push_back(m);
    }
  return out;
}

std::pair<int, int> same(int r, int c) { return {r, c}; }

const Eigen::Vector3d kOrigin0(-60.0, -45.0, 400.0);
const Eigen::Vector3d kOrigin1(-0.5, -44.0, 401.0);  // the robot moved 60 mm

}  // namespace

TEST_CASE("board axes: exact markers of a translated board agree exactly", "[calib][board_consistency]") {
  const BoardAxes a = fitBoardAxes(capture(kOrigin0, same));
  const BoardAxes b = fitBoardAxes(capture(kOrigin1, same));
  REQUIRE(a.ok);
  REQUIRE(b.ok);
  CHECK(a.markers == kRows * kCols);
  CHECK(a.rms_mm < 1e-9);
  CHECK((a.along_row - boardRotation().col(0)).norm() < 1e-12);
  CHECK((a.along_column - boardRotation().col(1)).norm() < 1e-12);
  const BoardAxesComparison cmp = compareBoardAxes(a, b);
  CHECK(cmp.turn == BoardTurn::same);
  CHECK(cmp.row_angle_deg < 1e-6);
  CHECK(cmp.column_angle_deg < 1e-6);
  CHECK(cmp.rotation_deg < 1e-6);
}

TEST_CASE("board axes: a capture numbered from an image turned 180 deg is turned_180", "[calib][board_consistency]") {
  const BoardAxes a = fitBoardAxes(capture(kOrigin0, same));
  const BoardAxes b = fitBoardAxes(capture(kOrigin1, [](int r, int c) { return std::pair(kRows - 1 - r, kCols - 1 - c); }));
  REQUIRE(b.ok);
  CHECK(b.rms_mm < 1e-9);  // the re-numbered grid fits (1) as well: only the axes tell
  const BoardAxesComparison cmp = compareBoardAxes(a, b);
  CHECK(cmp.turn == BoardTurn::turned_180);
  CHECK(cmp.row_angle_deg == Approx(180.0).margin(1e-6));
  CHECK(cmp.column_angle_deg == Approx(180.0).margin(1e-6));
  CHECK(cmp.rotation_deg == Approx(180.0).margin(1e-6));
  CHECK(describe(cmp.turn, cmp.rotation_deg) == "turned 180 deg");
}

TEST_CASE("board axes: mirrored left-right and top-bottom are told apart", "[calib][board_consistency]") {
  const BoardAxes a = fitBoardAxes(capture(kOrigin0, same));
  const BoardAxes lr = fitBoardAxes(capture(kOrigin1, [](int r, int c) { return std::pair(r, kCols - 1 - c); }));
  const BoardAxes tb = fitBoardAxes(capture(kOrigin1, [](int r, int c) { return std::pair(kRows - 1 - r, c); }));
  REQUIRE(lr.ok);
  REQUIRE(tb.ok);
  const BoardAxesComparison c_lr = compareBoardAxes(a, lr);
  CHECK(c_lr.turn == BoardTurn::mirrored_left_right);
  CHECK(c_lr.row_angle_deg == Approx(180.0).margin(1e-6));
  CHECK(c_lr.column_angle_deg < 1e-6);
  CHECK(c_lr.rotation_deg < 1e-6);
  CHECK(describe(c_lr.turn, c_lr.rotation_deg) == "mirrored left-right");
  const BoardAxesComparison c_tb = compareBoardAxes(a, tb);
  CHECK(c_tb.turn == BoardTurn::mirrored_top_bottom);
  CHECK(c_tb.row_angle_deg < 1e-6);
  CHECK(c_tb.column_angle_deg == Approx(180.0).margin(1e-6));
  CHECK(describe(c_tb.turn, c_tb.rotation_deg) == "mirrored top-bottom");
}

TEST_CASE("board axes: a square grid turned by 90 deg, or transposed", "[calib][board_consistency]") {
  constexpr int n = 7;
  const BoardAxes a = fitBoardAxes(capture(kOrigin0, same, 0.0, 1, n, n));
  // Turned a quarter: physical [r, c] is seen at [c, n - 1 - r].
  const BoardAxes q = fitBoardAxes(capture(kOrigin1, [](int r, int c) { return std::pair(c, n - 1 - r); }, 0.0, 1, n, n));
  REQUIRE(q.ok);
  const BoardAxesComparison c_q = compareBoardAxes(a, q);
  CHECK(c_q.turn == BoardTurn::turned);
  CHECK(c_q.rotation_deg == Approx(90.0).margin(1e-6));
  CHECK(describe(c_q.turn, c_q.rotation_deg) == "turned by 90 deg");
  // Rows and columns swapped: a mirror across the diagonal.
  const BoardAxes t = fitBoardAxes(capture(kOrigin1, [](int r, int c) { return std::pair(c, r); }, 0.0, 1, n, n));
  const BoardAxesComparison c_t = compareBoardAxes(a, t);
  CHECK(c_t.turn == BoardTurn::mirrored);
  CHECK(c_t.rotation_deg == Approx(90.0).margin(1e-6));
  CHECK(describe(c_t.turn, c_t.rotation_deg) == "mirrored left-right and turned by 90 deg");
}

TEST_CASE("board axes: measurement noise, a slight head rotation and missing markers pass",
          "[calib][board_consistency]") {
  // 0.05 mm per axis (5 x the simulator's marker noise): the axes agree within ~0.05 deg.
  const BoardAxes a = fitBoardAxes(capture(kOrigin0, same, 0.05, 11));
  const BoardAxes b = fitBoardAxes(capture(kOrigin1, same, 0.05, 12));
  REQUIRE(a.ok);
  REQUIRE(b.ok);
  CHECK(a.rms_mm == Approx(0.05 * std::sqrt(3.0)).epsilon(0.25));
  BoardAxesComparison cmp = compareBoardAxes(a, b);
  CHECK(cmp.turn == BoardTurn::same);
  CHECK(cmp.row_angle_deg < 0.1);
  CHECK(cmp.column_angle_deg < 0.1);

  // Only some markers in the second capture (holes, a partial view): the same axes.
  std::vector<BoardMarkerPosition> some;
  const auto all = capture(kOrigin1, same, 0.05, 13);
  for (std::size_t i = 0; i < all.size(); i += 4) some.push_back(all[i]);
  const BoardAxes s = fitBoardAxes(some);
  REQUIRE(s.ok);
  CHECK(s.markers == 16);
  CHECK(compareBoardAxes(a, s).turn == BoardTurn::same);

  // A board (or head) turned 3 deg about the board normal stays below the 5 deg threshold; 8 deg
  // does not, and is named by its angle.
  const Eigen::Matrix3d r = boardRotation();
  for (const double deg : {3.0, 8.0}) {
    const Eigen::Matrix3d turned = Eigen::AngleAxisd(deg * M_PI / 180.0, r.col(2)).toRotationMatrix() * r;
    const BoardAxes t = fitBoardAxes(capture(kOrigin1, same, 0.0, 1, kRows, kCols, turned));
    cmp = compareBoardAxes(a, t);
    CAPTURE(deg);
    CHECK(cmp.rotation_deg == Approx(deg).margin(0.1));
    CHECK(cmp.turn == (deg < kMaxBoardAxesAngleDeg ? BoardTurn::same : BoardTurn::turned));
  }
  CHECK(describe(BoardTurn::turned, 8.04) == "turned by 8 deg");
}

TEST_CASE("board axes: too few, collinear or non-finite markers say why the axes are unknown",
          "[calib][board_consistency][failure]") {
  auto all = capture(kOrigin0, same);
  const BoardAxes none = fitBoardAxes({});
  CHECK_FALSE(none.ok);
  CHECK_THAT(none.reason, Catch::Contains("only 0 markers"));
  const BoardAxes two = fitBoardAxes({all[0], all[10]});
  CHECK_FALSE(two.ok);
  CHECK_THAT(two.reason, Catch::Contains("at least 3"));
  // One row of the board: the column axis is not determined.
  const std::vector<BoardMarkerPosition> row(all.begin(), all.begin() + kCols);
  const BoardAxes line = fitBoardAxes(row);
  CHECK_FALSE(line.ok);
  CHECK_THAT(line.reason, Catch::Contains("one line"));
  // NaN positions (unusable markers) are left out, the rest still fit.
  for (std::size_t i = 0; i < all.size(); i += 2) all[i].sensor_mm.x() = std::numeric_limits<double>::quiet_NaN();
  const BoardAxes rest = fitBoardAxes(all);
  REQUIRE(rest.ok);
  CHECK(rest.markers == kRows * kCols / 2);
  CHECK((rest.along_row - boardRotation().col(0)).norm() < 1e-9);
}
