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
// calib/src/eye_in_hand/hand_eye.cpp runs these steps once per problem, one function each (the
// core); the driver decides what to run again on a changed problem (a capture left out, the
// sensor's points corrected, the gantry's axes compensated) and builds it. calib/src/eye_in_hand/
// paper_method.cpp holds what Method::paper does instead in steps 3 and 6. Messages name captures, markers, contacts
// and checks through SolveOptions::naming (naming.h); the result also carries their indices.
//
// The published method (Method::paper) is: jog the gantry from a reference pose (capture 0)
// through two orthogonal moves (captures 1 and 2); the rotation's axes are the two displacement
// directions, the third their cross product, orthonormalised; every touched marker gives t by
// (4) in the reference capture and t is their mean. It is kept for comparison: no consensus,
// no refinement, no uncertainty.
#include "gantrycal/calib/common/calibration.h"
#include "gantrycal/calib/common/check_gate.h"
#include "gantrycal/calib/eye_in_hand/diagnostics.h"
#include "gantrycal/calib/eye_in_hand/displacement_noise.h"
#include "gantrycal/calib/eye_in_hand/handedness.h"
#include "gantrycal/calib/eye_in_hand/move_consistency.h"
#include "gantrycal/calib/naming.h"
#include "gantrycal/calib/common/noise.h"
#include "gantrycal/calib/eye_in_hand/refinement.h"
#include "gantrycal/calib/eye_in_hand/residuals.h"
#include "gantrycal/calib/common/robust_loss.h"
#include "gantrycal/calib/eye_in_hand/rotation.h"
#include "gantrycal/calib/eye_in_hand/sensor_scale.h"
#include "gantrycal/calib/eye_in_hand/translation.h"
#include "gantrycal/calib/eye_in_hand/problem.h"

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

const char* methodName(Method method);

/// CalibrationOptions (noise, consensus, the checks' gate, naming), and this family's own.
struct SolveOptions : CalibrationOptions {
  Method method = Method::procrustes;
  RobustLoss loss = RobustLoss::huber;
  /// Robust loss threshold c in sigma (rotation IRLS, refinement); 0: defaultLossThreshold(loss).
  double loss_threshold_sigma = 0.0;
  double outlier_threshold_sigma = 5.0;    ///< observations beyond are named outliers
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
  SensorScaleOptions sensor_scale;  ///< measure / correct / refuse the sensor's scale (sensor_scale.h)
  MoveConsistencyOptions moves;     ///< robot moves against the sensor (move_consistency.h)
  MotionOptions motion;
  UnitsOptions units;
  int max_iterations = 50;  ///< IRLS and refinement
};

/// The eye-in-hand solve's result: the calibration (common/calibration.h: tool_T_sensor, its
/// uncertainty, contacts, checks, warnings) and the diagnostics of this family beside it.
struct SolveResult : Calibration {
  SolveResult() { frame = TargetFrame::tool; }

  Method method = Method::procrustes;
  /// The rotation is set from step 3 on (also on degenerate_motion and no_contact_consensus);
  /// the translation only when status is ok.
  bool refined = false;
  bool axes_compensated = false;  ///< the result is in the axes-corrected base frame

  // Diagnostics before solving
  UnitsCheck units;
  MotionDiagnostics motion;
  std::optional<AxisDiagnostics> axes;  ///< when the moves span three directions
  /// Set when a degenerate_motion refusal names the sensor's points shearing with depth
  /// (AxisDiagnostics::depth_shear, as a principal point off makes them): x and y per mm of z.
  std::optional<Eigen::Vector2d> depth_shear;
  /// With depth_shear: the linear map leaves the moves at the robot's usual noise with degrees of
  /// freedom to spare (false with 4 captures: a mistyped robot position would fit as well).
  bool depth_shear_explains = false;
  /// The sensor's scale measured against the robot's moves on the data as given (Method::procrustes,
  /// moves in >= 2 directions); Calibration::sensor_correction says whether it was corrected.
  std::optional<SensorScale> sensor_scale;
  /// Robot moves against what the sensor saw, on the data as given (move_consistency.h).
  MoveConsistency moves;
  /// The robot frame's handedness against the sensor's: true when the moves span 3 directions
  /// (they show a mirror themselves); otherwise only head_side verifies it.
  bool handedness_from_moves = false;
  /// The TCP on the sensor's side of the board at every capture (handedness.h), for the final
  /// rotation and translation.
  HeadSide head_side;
  /// Captures left out because they alone disagreed with the others (the rest determine the
  /// rotation); named in a warning.
  std::vector<int> dropped_captures;

  // Rotation fit
  std::vector<int> unshared_captures;  ///< captures sharing no marker with another (not used)
  std::vector<ObservationOutlier> outlier_observations;
  std::vector<int> outlier_markers;
  std::vector<int> outlier_captures;
  DisplacementResiduals displacement;  ///< per capture pair and per marker, final rotation
  std::vector<Eigen::Vector3d> robot_correction_mm;  ///< refinement's d_k (empty otherwise)

  // Translation
  Eigen::MatrixXd contact_distance_mm;  ///< pairwise |t_c - t_d| of the usable contacts
};

/// Solves `problem`. Never throws on bad data: every failure is a status with a message.
SolveResult solveHandEye(const HandEyeProblem& problem, const SolveOptions& options = {});

}  // namespace gantrycal::calib
