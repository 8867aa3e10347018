#pragma once
// The hand-eye solve of a gantry (translation-only) robot carrying a 3D sensor (eye in hand):
// tool_T_sensor with its uncertainty and the diagnostics a user needs to trust it.
//
//   1. input checks (invalid_input, insufficient_data);
//   2. units: sensor displacements against robot moves (units_mismatch); then every capture
//      pair's move against the sensor's view of it (move_consistency.h: inconsistent_moves, a
//      swapped pair or a capture off named; one capture off among >= 4 is left out);
//   3. rotation: robust weighted Procrustes over every pair of captures (rotation.h), or the
//      published two-move construction (Method::paper);
//      then the sensor's scale against the robot's moves (sensor_scale.h): beyond its noise the
//      solve continues on corrected sensor points (or, with SensorScaleMode::fixed, stops with
//      sensor_scale_mismatch);
//   4. observability of the rotation for the measured noise (degenerate_motion);
//   5. gantry axes from >= 3 non-coplanar moves (reported; compensated on request);
//   6. translation: every contact in every capture where it is seen (translation.h), robust
//      consensus (no_contact_consensus, unless accept_best_effort);
//   7. refinement (Ceres) and covariance (refinement.h);
//   8. residual tables, contacts, checks.
//
// calib/src/hand_eye.cpp runs these steps, one function each; calib/src/paper_method.cpp holds
// what Method::paper does instead in steps 3 and 6. Messages name captures, markers, contacts
// and checks through SolveOptions::naming (naming.h); the result also carries their indices.
//
// The published method (Method::paper) is: jog the gantry from a reference pose (capture 0)
// through two orthogonal moves (captures 1 and 2); the rotation's axes are the two displacement
// directions, the third their cross product, orthonormalised; every touched marker gives t by
// (4) in the reference capture and t is their mean. It is kept for comparison: no consensus,
// no refinement, no uncertainty.
#include "gantrycal/calib/check_gate.h"
#include "gantrycal/calib/diagnostics.h"
#include "gantrycal/calib/move_consistency.h"
#include "gantrycal/calib/naming.h"
#include "gantrycal/calib/noise.h"
#include "gantrycal/calib/refinement.h"
#include "gantrycal/calib/residuals.h"
#include "gantrycal/calib/robust_loss.h"
#include "gantrycal/calib/rotation.h"
#include "gantrycal/calib/sensor_scale.h"
#include "gantrycal/calib/translation.h"
#include "gantrycal/calib/types.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>
#include <string>
#include <vector>

namespace gantrycal::calib {

enum class Method {
  procrustes,  ///< ours: robust Procrustes + contact consensus + joint refinement
  paper,       ///< the published two-move method, for comparison
};

enum class Status {
  ok,
  invalid_input,         ///< malformed problem (bad capture index, NaN, duplicate observation...)
  insufficient_data,     ///< too few captures, shared markers or usable contacts
  units_mismatch,        ///< sensor and robot disagree on how far the board moved
  degenerate_motion,     ///< the moves do not determine the rotation (collinear, too short)
  no_contact_consensus,  ///< the contacts disagree and no set of them agrees
  sensor_scale_mismatch, ///< SensorScaleMode::fixed, and the sensor's scale is off beyond noise
  checks_disagree,       ///< the checks' errors are inconsistent with the predicted error (check_gate.h)
  inconsistent_moves,    ///< robot moves and what the sensor saw disagree (move_consistency.h)
};

const char* statusName(Status status);
const char* methodName(Method method);

struct SolveOptions {
  Method method = Method::procrustes;
  RobustLoss loss = RobustLoss::huber;
  /// Robust loss threshold c in sigma (rotation IRLS, refinement); 0: defaultLossThreshold(loss).
  double loss_threshold_sigma = 0.0;
  double outlier_threshold_sigma = 5.0;    ///< observations beyond are named outliers
  double consensus_threshold_sigma = 4.5;  ///< contacts agree within this (translation.h)
  bool refine = true;                      ///< Ceres refinement (Method::procrustes only)
  /// false (default): rotation from the displacements, t from the contacts (two-stage); true:
  /// the joint estimator, where the contacts also pull the rotation (refinement.h explains the
  /// trade-off; docs/accuracy.md has the figures).
  bool contacts_inform_rotation = false;
  /// When the contacts have no consensus: return ok with a best-effort translation (the
  /// geometric median of the contacts) marked `best_effort`, instead of no_contact_consensus.
  bool accept_best_effort = false;
  /// Estimate the gantry's axes (>= 3 non-coplanar moves) and solve in the corrected frame.
  bool compensate_axes = false;
  /// When the checks disagree with the result beyond their predicted error (check_gate.h): false
  /// (default) stops with checks_disagree, keeping the solution and the check table; true
  /// returns ok with a warning.
  bool accept_check_failures = false;
  double check_total_probability = 0.999;    ///< CheckGateOptions::total_probability
  double check_single_probability = 0.9999;  ///< CheckGateOptions::single_probability
  NoiseModel noise;  ///< priors (noise.h)
  SensorScaleOptions sensor_scale;  ///< measure / correct / refuse the sensor's scale (sensor_scale.h)
  MoveConsistencyOptions moves;     ///< robot moves against the sensor (move_consistency.h)
  MotionOptions motion;
  UnitsOptions units;
  int max_iterations = 50;  ///< IRLS and refinement
  Naming naming;  ///< how messages and warnings name captures, markers, contacts, checks
};

/// What a failure is about, by index, so that a caller can point at it without reading the
/// message: captures, contacts and checks index HandEyeProblem's vectors, markers are ids.
struct Concerns {
  std::vector<int> captures;
  std::vector<int> markers;
  std::vector<int> contacts;
  std::vector<int> checks;
  int observation = -1;  ///< index into HandEyeProblem::observations, -1: none

  bool empty() const {
    return captures.empty() && markers.empty() && contacts.empty() && checks.empty() && observation < 0;
  }
};

/// 1-sigma uncertainty of the result.
struct Uncertainty {
  double rotation_deg = 0.0;  ///< RMS rotation angle error, sqrt(trace) of the theta block
  Eigen::Vector3d rotation_axis_deg = Eigen::Vector3d::Zero();  ///< about tool x, y, z
  Eigen::Vector3d translation_mm = Eigen::Vector3d::Zero();     ///< tool x, y, z
  Matrix6d covariance = Matrix6d::Zero();  ///< (theta rad, t mm), see Refinement
};

/// One contact's row: what it said about t and how it fits the solution.
struct ContactResult {
  int contact = 0;  ///< index into HandEyeProblem::contacts
  int marker = 0;
  int captures = 0;  ///< captures where its marker is seen (0: unusable)
  bool inlier = false;
  Eigen::Vector3d tool_t_sensor_mm = Eigen::Vector3d::Zero();  ///< its own estimate (4)
  /// |its estimate - the consensus t| (or the best-effort t when there is no consensus), mm,
  /// and in units of the difference's sigma.
  double disagreement_mm = 0.0;
  double disagreement_sigma = 0.0;
  int agrees_with = 0;                  ///< number of other contacts it agrees with
  double nearest_mm = 0.0;              ///< distance to the nearest other contact's estimate
  Eigen::Vector3d residual_mm = Eigen::Vector3d::Zero();  ///< predicted - touched base, mm
  double residual_norm_mm = 0.0;
};

/// One check's row: measured (touched) vs predicted base position.
struct CheckResult {
  int check = 0;  ///< index into HandEyeProblem::checks
  int marker = 0;
  int captures = 0;  ///< 0: its marker is seen in no capture (nothing else is set)
  Eigen::Vector3d measured_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d predicted_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d error_mm = Eigen::Vector3d::Zero();  ///< predicted - measured, per base axis
  double error_norm_mm = 0.0;
  /// 1 sigma per base axis of the prediction (solution uncertainty + the marker's own noise),
  /// and the RMS error expected against a touch (adds the touch's noise).
  Eigen::Vector3d predicted_sigma_mm = Eigen::Vector3d::Zero();
  double expected_error_mm = 0.0;
};

struct SolveResult {
  Status status = Status::insufficient_data;
  std::string message;  ///< on failure: what is wrong and what to do (names via SolveOptions::naming)
  Concerns concerns;    ///< on failure: the captures, markers, contacts, checks `message` names
  Method method = Method::procrustes;

  /// tool_T_sensor: p_tool = tool_R_sensor * p_sensor + tool_t_sensor_mm. The rotation is set
  /// from step 3 on (also on degenerate_motion and no_contact_consensus); the translation only
  /// when status is ok.
  Eigen::Matrix3d tool_R_sensor = Eigen::Matrix3d::Identity();
  Eigen::Vector3d tool_t_sensor_mm = Eigen::Vector3d::Zero();
  Eigen::Isometry3d tool_T_sensor() const;

  std::optional<Uncertainty> uncertainty;  ///< Method::procrustes with status ok
  bool refined = false;
  bool best_effort = false;            ///< t is a best effort without consensus (see options)
  bool translation_redundant = false;  ///< false: t rests on one contact
  bool axes_compensated = false;       ///< the result is in the axes-corrected base frame

  // Diagnostics before solving
  UnitsCheck units;
  MotionDiagnostics motion;
  std::optional<AxisDiagnostics> axes;  ///< when the moves span three directions
  NoiseReport noise;
  /// The sensor's scale measured against the robot's moves on the data as given (Method::procrustes,
  /// moves in >= 2 directions).
  std::optional<SensorScale> sensor_scale;
  /// Robot moves against what the sensor saw, on the data as given (move_consistency.h).
  MoveConsistency moves;
  /// Captures left out because they alone disagreed with the others (the rest determine the
  /// rotation); named in a warning.
  std::vector<int> dropped_captures;
  /// The solve ran on corrected sensor points p = sensor_correction * p_sensor (sensor_scale.h);
  /// tool_T_sensor applies to corrected points. sigma: 1 sigma of the (mean) factor; of the
  /// depth-axis model, the larger of its two factors' sigmas.
  bool sensor_corrected = false;
  /// Direction-dependent: the depth-axis model (8) when it explains the full stretch, else the
  /// full stretch; false: a uniform factor.
  bool sensor_correction_full = false;
  Eigen::Matrix3d sensor_correction = Eigen::Matrix3d::Identity();
  double sensor_correction_sigma = 0.0;
  double uncorrected_translation_shift_mm = 0.0;  ///< what the correction moved t by, about

  // Rotation fit
  std::vector<int> unshared_captures;  ///< captures sharing no marker with another (not used)
  std::vector<ObservationOutlier> outlier_observations;
  std::vector<int> outlier_markers;
  std::vector<int> outlier_captures;
  DisplacementResiduals displacement;  ///< per capture pair and per marker, final rotation
  std::vector<Eigen::Vector3d> robot_correction_mm;  ///< refinement's d_k (empty otherwise)

  // Translation
  std::vector<ContactResult> contacts;  ///< one row per contact, in input order
  std::vector<int> outlier_contacts;    ///< contact indices outside the consensus
  Eigen::MatrixXd contact_distance_mm;  ///< pairwise |t_c - t_d| of the usable contacts

  // Checks
  std::vector<CheckResult> checks;  ///< one row per check, in input order
  double check_mean_mm = 0.0;       ///< over the checks whose marker is seen
  double check_max_mm = 0.0;
  double check_expected_mm = 0.0;   ///< mean of the checks' expected_error_mm
  /// The checks against their predicted error (check_gate.h); set when the solve got that far.
  std::optional<CheckGate> check_gate;

  std::vector<std::string> warnings;

  bool ok() const { return status == Status::ok; }
};

/// Solves `problem`. Never throws on bad data: every failure is a status with a message.
SolveResult solveHandEye(const HandEyeProblem& problem, const SolveOptions& options = {});

}  // namespace gantrycal::calib
