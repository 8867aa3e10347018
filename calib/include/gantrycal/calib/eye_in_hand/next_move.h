#pragma once
// The next move to capture (issue 28, the capture assistant's planner): for each candidate move
// of the head from the first capture, the rotation's covariance the displacements (2) would give
// with that capture added, predicted from the captures so far -- the new capture's markers are
// where the first capture saw them, moved by -R^T base_R_tool^T m (eq. (1) inverted, as
// synthetic.cpp makes them), and the covariance is displacementRotationCovariance's
// (refinement.h) of the problem with it. Next-best-view by the predicted covariance, as in
// Peng & Sturm 2019 and Rojtberg & Kuijper 2019, for a head that only translates.
//
// Candidates: the base axes and the diagonals of X and Y, both signs, at the lengths asked for
// (NextMoveOptions), less those the caller's `feasible` refuses. A move to where a capture
// already is is not one. They are ranked by the RMS error the rotation's covariance puts on the
// working points (A-optimal over the board's markers; with the contacts to come planned, the whole
// calibration's error there, translation included; without working points, by the rotation's
// sigma about its weakest axis). Once the moves span two
// directions but not three (10 mm or more along each counts), a move out of their plane (along Z
// for moves in X and Y) is what the plan recommends even when another would shrink the rotation's
// sigma more: only a third direction lets the moves show the robot frame's handedness
// (handedness.h) and a sensor whose points shear with depth (diagnostics.h).

#include "gantrycal/calib/common/noise.h"
#include "gantrycal/calib/eye_in_hand/problem.h"

#include <Eigen/Core>

#include <functional>
#include <string>
#include <vector>

namespace gantrycal::calib {

struct NextMoveOptions {
  /// Lengths to try across (along X, Y and their diagonals), mm: keep them within the view the
  /// first capture shows (the pipeline's max move in view), else the board leaves it.
  std::vector<double> lateral_mm{20.0, 40.0, 60.0, 80.0};
  /// Lengths to try along Z, mm (towards and away from the board, within the sensor's depth range).
  std::vector<double> vertical_mm{20.0, 40.0};
  /// A rotation sigma at or below this, deg, is the target reached (0: no target).
  double target_rotation_sigma_deg = 0.0;
  /// Working points in the sensor frame, mm (the first capture's markers: the board where the
  /// work is): the rotation's error is also given as the RMS over them of what it puts on each
  /// (workingPointSigmaMm; working_point_sigma_mm), and the candidates are ranked by that. Empty:
  /// ranked by the rotation's sigma, working_point_sigma_mm 0.
  std::vector<Eigen::Vector3d> working_points_sensor_mm;
  /// When set, a candidate move (base frame, from the first capture) it returns false for is not
  /// one: the caller's view and travel (the pipeline keeps the board in the image).
  std::function<bool(const Eigen::Vector3d& move_mm)> feasible;
  /// The markers the contacts will touch (ids the first capture sees: the touches the assistant
  /// will advise). Given, with working points, working_point_sigma_mm is the whole calibration's
  /// error at them -- the rotation's and the translation's these contacts give (the noise model's
  /// contact noise) -- as the solve's check rows predict it (J Sigma J^T, J = [-B [R p]x, B]:
  /// hand_eye.cpp) from the solve's own two-stage covariance (refinement.h), and the candidates
  /// are ranked by it. The rotation's error then counts with its lever arm from the contacts (t
  /// is fitted to them), not from the sensor. Empty: the rotation's share alone
  /// (workingPointSigmaMm, the lever arm from the sensor).
  std::vector<int> planned_contact_markers;
};

/// The error, mm, that a rotation covariance (rad^2, tool frame) puts on a point at
/// `sensor_point_mm`: a rotation error dtheta moves it by dtheta x (tool_R_sensor p), so its
/// covariance is [q]x C [q]x^T with q = tool_R_sensor p; its RMS length, sqrt(trace) (what the
/// length of a check's error shows; infinite for an infinite covariance).
double workingPointSigmaMm(const Eigen::Matrix3d& rotation_covariance, const Eigen::Matrix3d& tool_R_sensor,
                           const Eigen::Vector3d& sensor_point_mm);

/// One candidate: the move from the first capture and the rotation's sigma with it.
struct MovePrediction {
  Eigen::Vector3d move_mm = Eigen::Vector3d::Zero();  ///< base frame, from the first capture
  Eigen::Vector3d robot_mm = Eigen::Vector3d::Zero();  ///< where the head would stand
  /// The rotation's 1 sigma about its weakest axis with this capture added, deg (infinite when
  /// it would still not be determined: the moves spanning fewer than two directions of 10 mm).
  double rotation_sigma_deg = 0.0;
  /// The rotation's covariance with this capture added, rad^2, tool frame (infinite diagonal when
  /// it would not be determined).
  Eigen::Matrix3d rotation_covariance = Eigen::Matrix3d::Zero();
  /// The RMS error that rotation error puts on NextMoveOptions::working_points_sensor_mm, mm;
  /// with NextMoveOptions::planned_contact_markers, the whole calibration's error there (infinite
  /// when it would not be determined).
  double working_point_sigma_mm = 0.0;
};

struct NextMovePlan {
  bool ok = false;  ///< false: fewer than one capture, or no candidate (the message says why)
  std::string message;
  /// The rotation's 1 sigma about its weakest axis from the captures so far, deg (infinite while
  /// the moves do not determine it: fewer than two directions of 10 mm or more).
  double rotation_sigma_deg = 0.0;
  Eigen::Matrix3d rotation_covariance = Eigen::Matrix3d::Zero();  ///< rad^2, tool frame; as the candidates'
  double working_point_sigma_mm = 0.0;  ///< from the captures so far, as the candidates'
  bool moves_in_one_plane = true;  ///< the moves so far span fewer than three directions
  bool target_reached = false;     ///< options.target_rotation_sigma_deg reached already
  /// Every candidate, the smallest sigma first (working_point_sigma_mm when working points are
  /// given, else rotation_sigma_deg; the shorter move first among equals).
  std::vector<MovePrediction> candidates;
  /// The move recommended, an index into candidates: the shortest of those that give at least
  /// 95 % of the best one's gain in variance (sigma^2 now less sigma^2 after, in the ranking's
  /// sigma; while the rotation is open, within 1 % of the best sigma) -- of those out of the
  /// moves' plane while they span two directions but not three.
  int recommended = -1;
  /// working_point_sigma_mm counts the translation the planned contacts give (the whole error).
  bool includes_touches = false;
  /// What the planned contacts' own noise leaves at any point however well the rotation is known,
  /// mm: sqrt(3 / n) x contact sigma for n contacts (0 without planned contacts). A target below it
  /// needs more contacts, not more captures.
  double touch_floor_mm = 0.0;
};

/// The plan for the capture after those of `problem` (its observations and robot positions;
/// contacts and checks are not used), with the rotation estimated so far (tool_R_sensor) and the
/// noise the covariance assumes.
NextMovePlan planNextMove(const HandEyeProblem& problem, const Eigen::Matrix3d& tool_R_sensor,
                          const NoiseModel& noise, const NextMoveOptions& options = {});

}  // namespace gantrycal::calib
