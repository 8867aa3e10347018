#pragma once
// Robot moves against what the sensor saw. A board fixed on the table moves in the sensor's view
// exactly as the robot moved ((2) of rotation.h): for a capture pair (a, b) the mean displacement
// of their shared markers has the length of the move, and one rotation maps every pair's
// displacement onto its move. A robot position mistyped, two captures' positions swapped, or
// the board nudged between captures breaks that for the pairs of the captures concerned only:
//
//   length error   d_ab = s |mean_j (p_jb - p_ja)| - |robot_b - robot_a|,
//   capture misfit e_k  = mean_j (B R s p_jk + robot_k) - (the marker's mean of the same),
//
// with R the least-squares rotation and s = 1: the robot is the ruler, and a sensor's own scale
// error up to floor_relative passes (sensor_scale.h measures and corrects it). A mistake changes
// some lengths, a scale all of them by one factor. Hypotheses tested when the data disagree: two
// captures' robot positions swapped (the misfit falls to the noise when they are exchanged), one
// capture off (the rest agree without it: that capture is named, and with enough captures left it
// is dropped); before these, with moves spanning 3 directions: every move agrees once one robot
// axis is negated (a mirror: det -1 between the frames, which no rotation fits), the robot's
// frame counts one axis the other way (Z downwards, an inverted axis); when none holds but one
// least-squares s (Umeyama) makes all agree, it is a larger scale error of the sensor, not a mistake, and passes to the scale's own measurement.
#include "gantrycal/calib/naming.h"
#include "gantrycal/calib/common/calibration.h"
#include "gantrycal/calib/common/noise.h"
#include "gantrycal/calib/eye_in_hand/observation_index.h"
#include "gantrycal/calib/eye_in_hand/problem.h"

#include <Eigen/Core>

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace gantrycal::calib {

struct MoveConsistencyOptions {
  double significance_sigma = 8.0;  ///< a disagreement must exceed this many sigma of its noise,
  double floor_mm = 0.05;           ///< and this plus
  double floor_relative = 0.015;    ///< this fraction of the move (scale, axis errors, anisotropy)
};

/// One capture pair: the robot's move and the board's move the sensor saw.
struct PairMove {
  int a = 0, b = 0;
  int markers = 0;  ///< shared markers the sensor's move is the mean of
  double robot_mm = 0.0;   ///< |robot_b - robot_a|
  double sensor_mm = 0.0;  ///< |mean displacement| / s
  double error_mm = 0.0;   ///< sensor_mm - robot_mm
  double limit_mm = 0.0;   ///< |error_mm| above this is a disagreement
  bool consistent = true;
};

struct MoveConsistency {
  bool checked = false;  ///< at least 3 captures with shared markers
  bool ok = true;
  double scale = 1.0;    ///< s of the evaluation (1, or a least-squares s when only a scale explains the data)
  std::vector<PairMove> pairs;
  /// |e_k| per capture (0 for captures not used) and its limit.
  std::vector<double> capture_misfit_mm;
  double misfit_limit_mm = 0.0;
  /// The moves span 3 directions and agree once one robot axis is negated (and not as given):
  /// the robot's frame is left-handed against the sensor's (one axis counts the other way).
  bool mirrored = false;
  std::optional<std::pair<int, int>> swapped;  ///< the robot positions of these two look swapped
  std::optional<int> off;       ///< this capture alone disagrees: the rest agree without it
  bool off_droppable = false;   ///< ... and the rest still span 2 directions with >= 3 captures
  /// With >= 3 other captures: its robot position minus where the others put it, base frame.
  Eigen::Vector3d off_by_mm = Eigen::Vector3d::Zero();
  std::string message;  ///< when !ok: what disagrees, the likely cause and the fix
};

/// Checks the moves of the captures whose observations `use` keeps (all, before any robust fit:
/// a whole capture's mistake must not hide as outliers), with the noise floors `noise`.
MoveConsistency checkMoveConsistency(const HandEyeProblem& problem, const ObservationIndex& index,
                                     const std::vector<char>& use, const NoiseModel& noise,
                                     const MoveConsistencyOptions& options = {}, const Naming& naming = {});

/// Every capture pair's move with the robot as the ruler (s = 1): lengths and their error
/// (limit_mm and consistent left at their defaults).
std::vector<PairMove> pairLengths(const HandEyeProblem& problem, const ObservationIndex& index,
                                  const std::vector<char>& use);

/// Two captures at one robot position (within 1 mm) between which the sensor saw the board move
/// by more than 5 mm: one was given the other's position (issue 26). The message names both and
/// what the sensor saw; empty when there are none. `*about` gets the two captures.
std::string sharedRobotPosition(const HandEyeProblem& problem, const ObservationIndex& index,
                                const Naming& naming, Concerns* about);

/// A capture in which the board is turned against every other capture by more than
/// `min_turn_deg` and 8 sigma of the turn's noise, while the others agree among themselves: a gantry's head only
/// translates, so the head (or the sensor on it) turned, or the board moved, before it. The turn
/// between two captures is the Procrustes rotation of their shared markers about their centroids.
struct TurnedCapture {
  int capture = -1;
  double turn_deg = 0.0;  ///< the smallest turn against another capture
  Eigen::Vector3d axis_sensor = Eigen::Vector3d::UnitZ();  ///< about which, in the sensor frame
};
std::optional<TurnedCapture> turnedCapture(const HandEyeProblem& problem, const ObservationIndex& index,
                                           const std::vector<char>& use, double min_turn_deg = 0.3);

}  // namespace gantrycal::calib
