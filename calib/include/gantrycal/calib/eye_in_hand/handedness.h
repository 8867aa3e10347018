#pragma once
// The robot's frame against the sensor's: is one robot axis counted the other way (a Z that
// counts downwards, an inverted axis), which no rotation can express?
//
// With moves spanning 3 directions the moves show it themselves (move_consistency.h: they agree
// only once one robot axis is negated). Moves in one plane cannot: a reflection of vectors in a
// plane is a rotation of them, so the rotation fits either way. What still shows it is where the
// head is: at every capture the TCP is on the sensor's side of the board (the head looks at the
// board and touches it from the front). In the sensor frame, with the board's plane through the
// capture's markers (centroid c, normal n towards the sensor) and the TCP at -R^T t,
//
//   d_tcp = n . (-R^T t - c),   d_sensor = n . (0 - c) > 0,
//
// and a mirrored robot frame puts the TCP as far behind the board as it truly is in front of it
// (d_tcp -> -d_tcp, the translation off by twice that along the board's normal): with Z counted
// downwards the touches put the board above the head, with X or Y inverted the rotation turns the
// sensor to look up at the board from below. So the test tells the handedness only where the
// TCP stands farther in front of the board than the margin at one capture at least (`decisive`:
// the mirror would put it beyond the margin behind there); a TCP at the board's height when
// capturing cannot show it.
#include "gantrycal/calib/naming.h"
#include "gantrycal/calib/eye_in_hand/problem.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace gantrycal::calib {

struct HeadSideOptions {
  double margin_mm = 10.0;         ///< the TCP may be this far behind the board's plane (a tip at the board),
  double margin_relative = 0.05;   ///< or this fraction of the sensor's distance to it, whichever is larger
};

struct HeadSide {
  bool checked = false;  ///< a capture with >= 3 markers not on one line
  bool ok = true;
  int capture = -1;               ///< the capture where the TCP is farthest behind the board
  double tcp_mm = 0.0;            ///< the TCP's signed distance from the board there (> 0: the sensor's side)
  double sensor_mm = 0.0;         ///< the sensor's distance from the board there
  bool sensor_looks_up = false;   ///< the sensor's optical axis points up in base (z > 0.5)
  bool sensor_looks_down = false; ///< ... points down in base (z < -0.5)
  std::string message;            ///< when !ok: what is wrong and the key to set
  /// ok, and the TCP more than the margin in front of the board at one capture at least: a
  /// mirrored frame would have put it as far behind there, so the test shows the handedness. ok
  /// but not decisive: the TCP within the margin of the board's plane at every capture.
  bool decisive = false;
  int near_capture = -1;       ///< the capture where the TCP is farthest beyond its margin (checked)
  double near_tcp_mm = 0.0;    ///< its signed distance there
  double near_margin_mm = 0.0; ///< and the margin there
};

/// The side of the board the TCP is on, at every capture with markers in `use`, for the solve's
/// tool_R_sensor and tool_t_sensor.
HeadSide checkHeadSide(const HandEyeProblem& problem, const std::vector<char>& use,
                       const Eigen::Matrix3d& tool_R_sensor, const Eigen::Vector3d& tool_t_sensor_mm,
                       const HeadSideOptions& options = {}, const Naming& naming = {});

/// Why the head's side of the board does not show the handedness (`side` checked or not, ok
/// but not decisive): "no capture sees 3 markers off one line ..." or "the TCP is within the
/// margin of the board's plane at every capture (at most 8.0 mm in front of it, at capture 'x',
/// ...". Empty when decisive.
std::string headSideUndecided(const HeadSide& side, const Naming& naming = {});

/// The eigenvalues (ascending) of the scatter of the robot positions of `captures` (mm^2).
Eigen::Vector3d robotSpread(const HandEyeProblem& problem, const std::vector<int>& captures);

/// Whether the robot positions of `captures` span 3 directions (the smallest spread at least 3 %
/// of the largest, in length; 4 or more captures): then the moves show a mirrored robot frame
/// themselves.
bool spansThreeDirections(const HandEyeProblem& problem, const std::vector<int>& captures);

/// The captures with at least one observation in `problem`.
std::vector<int> observedCaptures(const HandEyeProblem& problem);

}  // namespace gantrycal::calib
