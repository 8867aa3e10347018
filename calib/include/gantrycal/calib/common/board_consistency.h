#pragma once
// Is the board oriented the same way in every capture? A gantry only translates the sensor
// (base_R_tool and tool_R_sensor are constant, (1) in types.h), so a board fixed on the table
// keeps the orientation of its grid in the sensor frame in every capture:
//
//   sensor_p_j,k = sensor_o_k + x_j * a + y_j * b        for every capture k,                   (1)
//
// with (x_j, y_j) marker j's position on the board (x along the columns, y along the rows, mm),
// a and b the board's grid axes in the sensor frame (unit vectors, the same for every k) and
// sensor_o_k the board origin, which moves with the robot. When the markers' indices come from
// each capture's own image (grids are numbered [0, 0] top-left as seen), a capture whose image
// and cloud are turned or mirrored (a camera flip setting such as ReverseX / ReverseY), or a
// board turned on the table, changes a and/or b by 90 or 180 deg: every marker of that capture
// carries another marker's index, and the solve would fit the wrong correspondences.
//
// Pure maths on marker positions with their board coordinates; the caller (the pipeline runner)
// pairs each measured marker with its board position from its grid index or ChArUco id.
#include <Eigen/Core>

#include <string>
#include <vector>

namespace gantrycal::calib {

/// Above this angle between a capture's grid axis and the reference capture's, the board counts
/// as turned or mirrored. The axes are fitted from all markers: with markers good to ~0.01-0.1 mm
/// over a board ~100 mm across the noise is ~0.005-0.05 deg, and a gantry's own angular errors
/// (pitch, yaw, roll of the head along its travel) are below ~0.05 deg, or (1) and the whole
/// calibration would not hold. The smallest turn a mis-numbered grid makes is 90 deg (square
/// grids; 180 deg otherwise). 5 deg is ~100 x above the noise and far below 90 deg.
inline constexpr double kMaxBoardAxesAngleDeg = 5.0;

/// One measured marker: its position on the board and in the sensor frame.
struct BoardMarkerPosition {
  Eigen::Vector2d board_mm = Eigen::Vector2d::Zero();   ///< x along the columns, y along the rows
  Eigen::Vector3d sensor_mm = Eigen::Vector3d::Zero();
};

/// The board's grid axes in one capture, fitted to (1) by least squares.
struct BoardAxes {
  bool ok = false;
  std::string reason;  ///< when not ok: why the axes are not determined
  /// Unit direction in the sensor frame of the board's +x: along a row, marker [0, 0] towards
  /// [0, cols - 1] (ChArUco: towards growing corner ids along a row).
  Eigen::Vector3d along_row = Eigen::Vector3d::Zero();
  /// Unit direction of the board's +y: along a column, [0, 0] towards [rows - 1, 0].
  Eigen::Vector3d along_column = Eigen::Vector3d::Zero();
  double rms_mm = 0.0;  ///< RMS residual of (1)
  int markers = 0;      ///< markers used
};

/// Fits a, b and o of (1) to one capture's markers: a, b = P^T X (X^T X)^-1 over the centred
/// board coordinates X and sensor positions P. Needs at least 3 markers not all on one line
/// (the smaller spread of the board coordinates at least 1 % of the larger); otherwise
/// `ok` is false and `reason` says what is missing. Non-finite positions are skipped.
BoardAxes fitBoardAxes(const std::vector<BoardMarkerPosition>& markers);

/// How a capture's board is oriented relative to the reference capture's.
enum class BoardTurn {
  same,                 ///< both axes agree within the threshold
  turned_180,           ///< both axes reversed: turned 180 deg in the board plane
  turned,               ///< turned by some other angle (e.g. 90 deg), handedness kept
  mirrored_left_right,  ///< the row direction reversed, the column direction kept
  mirrored_top_bottom,  ///< the column direction reversed, the row direction kept
  mirrored              ///< handedness reversed otherwise: mirrored left-right and turned by
                        ///< rotation_deg (e.g. rows and columns swapped: 90 deg)
};

/// "oriented the same way", "turned 180 deg", "turned by 90 deg", "mirrored left-right", ...
std::string describe(BoardTurn turn, double rotation_deg);

struct BoardAxesComparison {
  BoardTurn turn = BoardTurn::same;
  double row_angle_deg = 0.0;     ///< between the two along_row directions, 0..180
  double column_angle_deg = 0.0;  ///< between the two along_column directions, 0..180
  /// Angle of the rotation taking the reference's board frame (along_row, along_column, their
  /// cross product) to this one's, 0..180. For a mirrored board: after undoing a left-right
  /// mirror (reversing along_row), so 0 for mirrored_left_right, 180 for mirrored_top_bottom.
  double rotation_deg = 0.0;
};

/// Compares `other` with `reference` (both ok): `same` when both axis angles are at most
/// `max_angle_deg`; otherwise the handedness (sign of the two frames' normals) tells a turn
/// from a mirror, and the reversed axis names the mirror.
BoardAxesComparison compareBoardAxes(const BoardAxes& reference, const BoardAxes& other,
                                     double max_angle_deg = kMaxBoardAxesAngleDeg);

}  // namespace gantrycal::calib
