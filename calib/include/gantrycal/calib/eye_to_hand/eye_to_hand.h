#pragma once
// The eye-to-hand solve: a 3D sensor fixed above a gantry's work area, a board fixed on the table
// in its view, markers touched with the TCP. No robot moves enter: the result base_T_sensor,
//
//   base_q_c = base_R_sensor * sensor_x_m(c) + base_t_sensor          (1)
//
// for every touched marker m(c), is an absolute-orientation problem between the touched base
// positions q_c and the markers' true sensor-frame positions x_m. The solve, one function each
// in calib/src/eye_to_hand/eye_to_hand.cpp:
//
//   1. input checks (invalid_input, insufficient_data);
//   2. every marker averaged over the captures (weights as MarkerObservation::weight); each
//      capture against the others (a board moved between captures: board_moved, named);
//      the sensor's noise measured from the captures' scatter (>= 2 captures);
//   3. the board model: x_m = o + b_x(m) a + b_y(m) b (board_consistency.h's (1): a, b the grid's
//      axes times the *measured* pitch, board_pitch.h) fitted by weighted least squares to every
//      marker seen; what the fit leaves is each marker's repeating bias (print, extraction) plus
//      the averaged noise, and splits by their variances: each marker's estimate is the best
//      linear unbiased predictor
//        x^_m = f_m + k_m (y_m - f_m),  k_m = s_b^2 / (s_b^2 + s_m^2),  s_m^2 = s_sensor^2 / W_m,
//      so that the touched markers carry the precision of all markers where the board is as
//      printed (k_m -> 0), and their own average where it is not (k_m -> 1);
//   4. units (contacts in metres against the sensor's millimetres: units_mismatch), then the
//      touched markers' spread: on one line (or nearly: the condition number s1/s2 of their
//      centred positions above max_touch_condition) the rotation about that line is not
//      determined (collinear_touches, naming markers to touch instead);
//   5. consensus: every well-conditioned triple of contacts that agrees within itself at the
//      touch-noise prior is fitted, its support grown and refitted (Mahalanobis distance of each
//      contact's residual, touch + marker noise + the fit's prediction, the touch noise the larger
//      of the prior and the robust scatter of a fit to all touches, at most 3 x the prior); the
//      unique largest consistent set is kept, the rest named and left out (no_contact_consensus
//      when there is no such set);
//   6. weighted absolute orientation on the inliers (weights 1 / (s_touch^2 + var x^_m)): the
//      SVD solution of Umeyama (1991, "Least-squares estimation of transformation parameters
//      between two point patterns", IEEE PAMI 13(4)); Arun, Huang & Blostein (1987) and Horn
//      (1987) give the same closed form. With isotropic per-point noise the weighted problem is
//      the maximum-likelihood one, so no iterative refinement is needed;
//   7. the touch noise measured from the residuals (3 L - 6 degrees of freedom), the 1-sigma
//      covariance of (theta, t) from the normal equations;
//   8. checks predicted through (1) and gated exactly as for eye_in_hand (check_gate.h).
//
// Pure maths on Eigen types; messages name captures, markers, contacts and checks through
// EyeToHandOptions::naming. The statuses are common/calibration.h's (those of this mounting:
// collinear_touches, board_moved).
#include "gantrycal/calib/common/calibration.h"
#include "gantrycal/calib/common/check_gate.h"
#include "gantrycal/calib/common/geometry.h"
#include "gantrycal/calib/common/noise.h"
#include "gantrycal/calib/common/observations.h"
#include "gantrycal/calib/naming.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>
#include <string>
#include <vector>

namespace gantrycal::calib {

/// Everything the solve needs. Captures are 0..captures-1.
struct EyeToHandProblem {
  int captures = 0;  ///< views of the static board
  std::vector<MarkerObservation> observations;  ///< at most one per (capture, marker)
  /// Declared board position of each marker id (x along the rows, y along the columns, mm;
  /// board_consistency.h). Empty: no board model (each marker's own average is used).
  std::vector<Eigen::Vector2d> board_mm;
  std::vector<TouchedMarker> contacts;  ///< used to solve
  std::vector<TouchedMarker> checks;    ///< only reported
  /// Per check (or empty): what its base position carries beyond the touch's noise, mm^2 (a
  /// correction applied to it, e.g. for a rotary C axis); part of its expected error.
  std::vector<Eigen::Matrix3d> check_covariance_mm2;
  /// Per contact (or empty): the same for a contact (a contact touched once at a C angle other
  /// than 0, moved by the axis's offset there): it weighs the contact (extraTouchVariance).
  std::vector<Eigen::Matrix3d> contact_covariance_mm2;
};

/// CalibrationOptions (noise: sensor_sigma_mm and contact_sigma_mm; robot_sigma_mm does not
/// enter), and this family's own.
struct EyeToHandOptions : CalibrationOptions {
  bool use_board_model = true;              ///< step 3; false: each marker's own average
  /// Largest condition number s1 / s2 of the touched markers' centred positions; above it they
  /// count as on one line. 5: the touched set is at least a fifth as wide as it is long (a
  /// board's four corners: ~1.3; a thin triangle of a 120 mm row and one marker 15 mm off it: 8,
  /// whose rotation about the row is ~8 x worse determined than along it).
  double max_touch_condition = 5.0;
  /// A capture whose markers lie this many sigma (RMS per axis, of the sensor noise) from the
  /// others' is one where the board had moved.
  double board_moved_threshold_sigma = 6.0;
  /// The user declared how the controller counts its axes (dataset.yaml's robot_axes): touches in
  /// one plane cannot show a Z counted downwards, so without it a warning says so.
  bool robot_axes_declared = false;
};

/// One marker as the solve estimates it in the sensor frame.
struct EyeToHandMarker {
  int marker = 0;
  int captures = 0;  ///< captures that see it
  double weight_sum = 0.0;
  Eigen::Vector3d mean_mm = Eigen::Vector3d::Zero();     ///< weighted mean over the captures
  Eigen::Vector3d sensor_mm = Eigen::Vector3d::Zero();   ///< the estimate used (step 3)
  Eigen::Vector3d board_residual_mm = Eigen::Vector3d::Zero();  ///< mean - board model (0: no model)
  double sigma_mm = 0.0;  ///< 1 sigma per axis of sensor_mm
};

/// The board model of step 3.
struct EyeToHandBoard {
  bool fitted = false;
  int markers = 0;
  Eigen::Vector3d origin_mm = Eigen::Vector3d::Zero();  ///< o: board (0, 0) in the sensor frame
  Eigen::Vector3d along_row = Eigen::Vector3d::Zero();     ///< a: sensor mm per board mm along x
  Eigen::Vector3d along_column = Eigen::Vector3d::Zero();  ///< b: along y
  double pitch_ratio = 1.0;    ///< (|a| + |b|) / 2: measured pitch / declared
  double residual_rms_mm = 0.0;  ///< per axis, of the mean positions about the model
  double bias_sigma_mm = 0.0;  ///< per axis, the markers' repeating deviation from the model
};

/// One capture against the others (step 2).
struct EyeToHandCapture {
  int capture = 0;
  int markers = 0;
  Eigen::Vector3d shift_mm = Eigen::Vector3d::Zero();  ///< mean of its markers - the reference
  double rms_mm = 0.0;     ///< RMS per axis of its markers about the reference
  double sigma = 0.0;      ///< rms_mm over the sensor's noise (about 1 when the board stayed)
  bool moved = false;
};

/// The eye-to-hand solve's result: the calibration (common/calibration.h: base_T_sensor, its
/// uncertainty (theta about base x y z, t in base), the contacts (each with its predicted base
/// position and its residual's Mahalanobis distance, disagreement_sigma), checks, warnings) and
/// the diagnostics of this family beside it. The transform is set when ok and on checks_disagree.
struct EyeToHandResult : Calibration {
  EyeToHandResult() { frame = TargetFrame::base; }

  EyeToHandBoard board;
  std::vector<EyeToHandMarker> markers;    ///< every marker seen, by id
  std::vector<EyeToHandCapture> captures;  ///< each capture against the others
  /// Condition number s1 / s2 of the touched markers used (infinite: on one line).
  double touch_condition = 0.0;
  std::vector<int> suggested_markers;  ///< on collinear_touches: markers to touch instead

  /// The sensor's scale against the touches (the robot as the ruler): the lengths the sensor
  /// sees between the touched markers over those the robot touched (Umeyama's similarity scale,
  /// inverted), with its 1 sigma; set when >= 3 touches were fitted. Beyond 4 sigma (and 0.1 %) a
  /// warning; on no_contact_consensus the message says when a scale alone reconciles the touches.
  bool scale_measured = false;
  double sensor_vs_touches = 1.0;
  double sensor_vs_touches_sigma = 0.0;

  double contact_rms_mm = 0.0;  ///< RMS per axis of the inliers' residuals
};

/// Solves `problem`. Never throws on bad data: every failure is a status with a message.
EyeToHandResult solveEyeToHand(const EyeToHandProblem& problem, const EyeToHandOptions& options = {});

}  // namespace gantrycal::calib
