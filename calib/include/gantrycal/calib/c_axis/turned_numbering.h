#pragma once
// A grid board seen by a sensor that turns with the C axis (issue 29, "sensor after C"): which
// marker is which in every capture.
//
// A chessboard's or circle grid's markers carry no ids: each capture's image numbers them as it
// shows them ([0, 0] top-left; turned views as MarkerExtraction::setTurnedViews says). A sensor
// after C sees the board turned by the C angle, so the numbering of a turned capture is the
// reference capture's (the first; dataset.yaml's touches name markers as it numbers them)
// composed with a turn of the board onto itself,
//
//   id_seen = T^k (id_reference),   k in {0, 2} (k in {0, 1, 2, 3} for a square grid),          (1)
//
// T the quarter turn of the grid about its centre ((r, c) -> (c, n - 1 - r)), T^2 the half turn
// ((r, c) -> (rows - 1 - r, cols - 1 - c)). The markers' positions cannot tell k: the board's
// point set is the same after T^k, so a rigid fit to the reference's markers is as good with
// every k (and the after-C solve would fit a turn off by 180 deg, or C counted the other way,
// to wrong correspondences). The robot's moves at that C angle tell it: the sensor sees a move
// m as the shift d = -base_R_sensor^T m (eye_in_hand/rotation.h (2)), which gives the sensor's
// turn about the gantry's Z at that angle, and with it where the board lies in base; of the
// numberings (1) the one that puts the board where the reference capture saw it holds. The
// steps:
//
//   1. per C angle (readings within same_angle_deg), each capture's numbering against the
//      angle's first (its board's grid axes in the sensor frame, calib/common/board_consistency.h:
//      the sensor does not turn between them, so the axes agree for the right k);
//   2. base_R_sensor at one angle from its moves (eye_in_hand/rotation.h, the angle with the
//      most captures whose moves span two directions);
//   3. every other angle's turn about Z from its moves against it: theta = atan2(sum (e x -m).z,
//      sum e . -m) over the angle's pairs of captures, e = base_R_sensor_ref d, horizontal parts
//      (the axis's tilt, a few degrees at most, moves theta by its square); each move's length as
//      seen within 5 % + 0.5 mm of the robot's (at every angle), every pair's turn within
//      max_pair_spread_deg of theta, and every angle's theta within min_turn_agreement_deg + 20 %
//      of its reading's turn (wrapped) with one direction of C for all, else refused
//      (moves_disagree): a wrong numbering is never taken from moves that disagree. When that
//      direction rests on one angle alone (the only one whose turn fits one direction) whose moves
//      lie on one line (none 30 to 150 deg apart), and its turn half a turn round fits the other
//      direction (near a quarter turn), refused (direction_unconfirmed): two robot positions
//      swapped there would turn the move round, and the numbering half a turn off would fit it;
//   4. per angle the k whose board frame in base, base_R_sensor F(k), is nearest the reference
//      capture's: within max_misfit_deg (the alternatives are 90 or 180 deg away).
//
// An angle without a move across Z (min_move_mm) cannot be resolved: refused, never guessed
// (the C reading alone cannot tell T^2 from C counted the other way at 90 and 180 deg).
//
// Pure maths on Eigen types, no I/O.
#include "gantrycal/calib/board.h"
#include "gantrycal/calib/c_axis/sensor_after_c.h"
#include "gantrycal/calib/common/calibration.h"
#include "gantrycal/calib/naming.h"

#include <string>
#include <vector>

namespace gantrycal::calib {

/// The quarter turns (1) of `board` onto itself: {0, 2} for a rows x cols grid, {0, 1, 2, 3} for
/// a square one; {0} for ChArUco (its markers carry their ids) and asymmetric circle grids
/// (not resolved here).
std::vector<int> boardQuarterTurns(const Board& board);

/// The ids of (1): returned[i] is the id marker i of a numbering turned by `quarters` quarter
/// turns carries in the unturned one (board.markerCount() entries; identity for quarters 0).
/// `quarters` must be one of boardQuarterTurns(board).
std::vector<int> turnedIds(const Board& board, int quarters);

struct TurnedNumberingOptions {
  double same_angle_deg = 0.01;   ///< readings closer than this are one angle (SensorAfterCOptions')
  /// A move across Z (its horizontal part) at least this long at an angle tells its numbering.
  double min_move_mm = 10.0;
  /// Step 4: the board's frame in base within this of the reference's; the alternatives are 90
  /// or 180 deg away, the turn from moves good to a few degrees.
  double max_misfit_deg = 30.0;
  /// Step 3: each pair's turn within this of the angle's (the turn from moves is good to a fraction
  /// of a degree; a typed robot position moves it by degrees).
  double max_pair_spread_deg = 5.0;
  /// Step 3: the turn within this plus 20 % of the readings' turn of it (either way: C may count
  /// the other way, the encoder's scale be off).
  double min_turn_agreement_deg = 10.0;
  double sensor_sigma_mm = 0.05;  ///< the rotation fit's residual floor is a tenth of it
  Naming naming;
};

enum class TurnedNumberingReason {
  none,
  invalid_input,       ///< sizes that do not match, an asymmetric circle grid (invalid_input)
  capture_unnumbered,  ///< the first capture, or another with markers, sees too few for a frame (insufficient_data)
  no_rotation,         ///< no angle's moves give a rotation (degenerate_motion, as the after-C solve's)
  no_move_at_angle,    ///< an angle's captures have no move across Z to tell their numbering (insufficient_data)
  moves_disagree,      ///< step 3's checks: a move's length, the pairs' turns, the turn against C (inconsistent_moves)
  no_numbering_fits,   ///< no numbering puts the board where the reference saw it (inconsistent_moves)
  turned_within_angle,    ///< two captures at one C angle see the board turned or mirrored (inconsistent_moves)
  direction_unconfirmed   ///< C's direction rests on moves along one line at one angle (insufficient_data)
};

/// Step 3 and 4's row: one C angle.
struct TurnedAngle {
  double c_deg = 0.0;         ///< the reading (the angle's first capture's)
  std::vector<int> captures;  ///< with markers, at it
  bool resolved = false;      ///< its moves gave the turn (or it is step 2's angle)
  double turn_deg = 0.0;      ///< the sensor's turn about Z from step 2's angle, from the moves
  int quarters = 0;           ///< the numbering's turn (1) of the angle's first capture
  double misfit_deg = 0.0;    ///< its board frame's angle from the reference's
  double next_misfit_deg = 0.0;  ///< the next best numbering's (the margin)
};

struct TurnedNumbering {
  Status status = Status::ok;
  TurnedNumberingReason reason = TurnedNumberingReason::none;
  std::string message;
  Concerns concerns;
  bool ok() const { return status == Status::ok; }

  int reference_capture = -1;  ///< capture 0 once it has markers: the numbering every other takes
  int rotation_angle = -1;     ///< step 2's angle (index into angles); -1: no angle's moves gave one
  /// Per capture: the quarter turns (1) its markers' ids are to be mapped by (turnedIds), 0 for a
  /// capture without markers. With one C angle only, step 1's alone (nothing turned by C).
  std::vector<int> quarters;
  std::vector<TurnedAngle> angles;  ///< per distinct C angle, in order of first capture
};

/// Steps 1-4 for `problem`'s captures (its observations' ids as each capture numbered them).
/// For a ChArUco board every capture's quarters are 0.
TurnedNumbering resolveTurnedNumbering(const SensorAfterCProblem& problem, const Board& board,
                                       const TurnedNumberingOptions& options = {});

/// What steps 2-4 can tell before any capture is read (`validate`), from the captures' C readings
/// and robot positions alone, each capture taken as seeing the board and every angle's moves as
/// turning the sensor by its reading (C counted as declared, the encoder exact).
struct TurnedNumberingForecast {
  /// none, or the refusal these positions make: no_rotation (step 2), no_move_at_angle (an angle
  /// without a move of min_move_mm across Z), direction_unconfirmed (step 3).
  TurnedNumberingReason reason = TurnedNumberingReason::none;
  std::vector<TurnedAngle> angles;  ///< c_deg and captures, grouped as step 1 (in order of first capture)
  std::vector<double> longest_move_mm;  ///< per angle: its longest move across Z (the XY part), mm
  int rotation_angle = -1;  ///< step 2's angle as the positions choose it (its rotation fit may still fail)
  int angle = -1;           ///< the angle `reason` concerns (index into angles)
};

/// resolveTurnedNumbering's refusals that rest on the robot positions and C readings alone, in
/// the order it makes them. Steps 2 and 3 as above, with every pair of captures sharing markers:
/// a refusal forecast is made with the captures' own data too; none forecast can still be one
/// (markers not shared across a move, moves that disagree, a rotation fit that fails).
TurnedNumberingForecast forecastTurnedNumbering(const std::vector<double>& capture_c_deg,
                                                const std::vector<Eigen::Vector3d>& robot_mm,
                                                const TurnedNumberingOptions& options = {});

/// `problem` with each capture's observation ids mapped by `quarters` (turnedIds).
SensorAfterCProblem renumbered(const SensorAfterCProblem& problem, const Board& board, const std::vector<int>& quarters);

}  // namespace gantrycal::calib
