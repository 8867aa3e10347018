#pragma once
// Checks on the data before solving: units, observability of the rotation, the gantry's axes.
#include "gantrycal/calib/naming.h"
#include "gantrycal/calib/common/noise.h"
#include "gantrycal/calib/eye_in_hand/observation_index.h"
#include "gantrycal/calib/eye_in_hand/problem.h"

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

namespace gantrycal::calib {

// ---------------------------------------------------------------------------------------------
// Units
// ---------------------------------------------------------------------------------------------

enum class UnitsVerdict {
  not_checked,      ///< neither the robot nor the board moved measurably
  consistent,       ///< the sensor sees the board move as far as the robot moved (within 1 %)
  scale_warning,    ///< within tolerance but more than 1 % off (sensor or gantry scale error)
  cloud_in_metres,  ///< sensor displacements ~0.001x the robot's
  cloud_in_millimetres_or_robot_in_metres,  ///< sensor displacements ~1000x the robot's
  robot_in_foreign_units,  ///< sensor displacements ~10x or ~25.4x the robot's: centimetres, inches
  mismatch,         ///< any other ratio beyond tolerance
  one_capture_off,  ///< the ratio is right without one capture (`capture`): its robot position is off
};

struct UnitsCheck {
  bool ok = true;  ///< false: the solve stops with Status::units_mismatch
  UnitsVerdict verdict = UnitsVerdict::not_checked;
  /// Least-squares scale s of |sensor displacement| = s |robot move| over the longer moves.
  double sensor_to_robot = 1.0;
  int pairs_used = 0;
  int capture = -1;  ///< one_capture_off: the capture whose robot position disagrees with all others
  std::string message;  ///< what it looks like and how to set the units (empty when consistent)
};

struct UnitsOptions {
  double tolerance = 0.2;     ///< ok while 1/(1+tol) <= ratio <= 1+tol
  double warn_above = 0.01;   ///< warn when |ratio - 1| is above this
};

/// Compares how far the sensor saw each marker move with how far the robot moved, for the
/// capture pairs with a move of at least half the longest (a rigidly mounted sensor sees the
/// board move exactly as far as the robot moved, eq. (2)).
UnitsCheck checkUnits(const HandEyeProblem& problem, const ObservationIndex& index,
                      const NoiseModel& noise, const UnitsOptions& options = {});

// ---------------------------------------------------------------------------------------------
// Observability of the rotation
// ---------------------------------------------------------------------------------------------

enum class MotionProblem {
  none,
  no_motion,  ///< the robot did not move measurably
  collinear,  ///< the moves span one direction: the rotation about it is not observable
  too_short,  ///< two directions, but too short for the measured noise
};

struct MotionOptions {
  /// Largest acceptable predicted 1-sigma rotation error about any axis, degrees.
  double max_rotation_sigma_deg = 0.1;
  /// The longest move from the reference capture that keeps the board in view, mm (0: not
  /// known). A move beyond it (or beyond 5 times the robot's extent seen in the data and 500 mm)
  /// is not suggested: more captures within the view are (issue 26).
  double max_move_in_view_mm = 0.0;
};

struct MotionDiagnostics {
  bool ok = false;
  MotionProblem problem = MotionProblem::none;
  std::string message;  ///< what is wrong and which move to add (empty when ok)
  int captures_used = 0;  ///< captures with a marker also seen in another capture
  /// Principal directions of the robot positions of those captures (columns, base frame) and
  /// the extent (max - min of the positions along each), descending.
  Eigen::Matrix3d directions = Eigen::Matrix3d::Identity();
  Eigen::Vector3d extent_mm = Eigen::Vector3d::Zero();
  int rank = 0;            ///< directions whose extent reaches required_move_mm
  double condition = 0.0;  ///< extent(0) / extent(1) (infinite when collinear)
  double move_noise_mm = 0.0;  ///< 1 sigma per axis of one measured move (robot + mean sensor)
  /// Shortest move in a second direction that gives max_rotation_sigma_deg.
  double required_move_mm = 0.0;
  /// Predicted 1-sigma rotation error about the worst-determined axis, degrees (inf: none).
  double rotation_sigma_deg = 0.0;
  Eigen::Vector3d weakest_rotation_axis = Eigen::Vector3d::UnitX();  ///< base frame
  /// When !ok: a capture to add, `suggested_move_mm` from capture `suggested_from_capture`
  /// along the base axis `suggested_direction`, i.e. at robot position `suggested_robot_mm`.
  int suggested_from_capture = 0;
  Eigen::Vector3d suggested_direction = Eigen::Vector3d::Zero();
  double suggested_move_mm = 0.0;
  Eigen::Vector3d suggested_robot_mm = Eigen::Vector3d::Zero();
  /// The move needed is longer than any that keeps the board in view (or than 5 times the
  /// robot's extent seen and 500 mm): `suggested_captures` more captures within the view instead.
  bool beyond_view = false;
  int suggested_captures = 0;
};

/// Rank and conditioning of the robot translations of the captures in use, and the predicted
/// rotation error (`rotation_covariance`, tool frame, rad^2; nullopt when singular) against
/// the limit. `use[o]` false leaves observation o out. The message names the capture to move
/// from (`suggested_from_capture`) through `naming`.
MotionDiagnostics analyzeMotion(const HandEyeProblem& problem, const ObservationIndex& index,
                                const std::vector<char>& use,
                                const std::optional<Eigen::Matrix3d>& rotation_covariance,
                                const NoiseModel& noise, const MotionOptions& options = {},
                                const Naming& naming = {});

// ---------------------------------------------------------------------------------------------
// Gantry axes
// ---------------------------------------------------------------------------------------------

/// The gantry's axes as the sensor saw them move. With A the true moves of the commanded unit
/// moves (columns: X, Y, Z axes), (2) becomes sensor_shift = -R^T base_R_tool^T A robot_move;
/// the 3x3 map S = -R^T base_R_tool^T A is fitted by least squares from >= 3 non-coplanar moves.
/// Column norms and angles of S are those of A: each axis' scale and the angles between them.
/// A = base_R_tool R (-S) is unique up to a rotation of the whole base; the QR decomposition
/// -S = Q U fixes it with the true X axis along x and Y in the xy plane: A = U (upper triangular).
/// The scale includes the sensor's own scale error (the two cannot be told apart).
struct AxisDiagnostics {
  Eigen::Vector3d scale_error_ppm = Eigen::Vector3d::Zero();  ///< |A_i| - 1 for X, Y, Z
  Eigen::Vector3d scale_sigma_ppm = Eigen::Vector3d::Zero();
  /// angle(X, Y) - 90, angle(X, Z) - 90, angle(Y, Z) - 90, degrees
  Eigen::Vector3d squareness_deg = Eigen::Vector3d::Zero();
  Eigen::Vector3d squareness_sigma_deg = Eigen::Vector3d::Zero();
  /// U: true move = U * commanded move, in the base frame fixed as above.
  Eigen::Matrix3d true_from_commanded = Eigen::Matrix3d::Identity();
  double fit_rms_mm = 0.0;  ///< RMS residual of the linear fit
  /// The same map read on the sensor's side (issue 26): -S = N Q, N upper triangular in the
  /// sensor's axes with a positive diagonal, Q orthogonal (an RQ decomposition). A rigid sensor on
  /// square axes gives N = I. A depth map back-projected with its principal point off by (dcx, dcy)
  /// px shears its points with depth: x' = (u - cx - dcx) z / fx = x - (dcx / fx) z, so
  /// N = [[1, 0, -dcx / fx], [0, 1, -dcy / fy], [0, 0, 1]]. A gantry's Z axis as far off square
  /// reads the same in S (the two cannot be told apart from the moves; their sizes can: a gantry's
  /// axes are square to 0.01-0.05 deg, a principal point a few px off is degrees).
  Eigen::Matrix3d sensor_side = Eigen::Matrix3d::Identity();
  /// N(0, 2) / N(2, 2) and N(1, 2) / N(2, 2): how far the sensor's x and y move per mm along its z
  /// beyond what a rigid sensor does (mm / mm).
  Eigen::Vector2d depth_shear = Eigen::Vector2d::Zero();
  double depth_shear_sigma = 0.0;  ///< 1 sigma of each (the largest of S's entries' sigmas)
  /// Degrees of freedom the per-capture residual of the linear fit has: 3 (captures - 1) - 9; with
  /// 0 (4 captures) the map fits any data exactly, a mistyped robot position included.
  int fit_dof = 0;
  /// The noise per axis of one capture's position the linear fit leaves (its per-capture residuals,
  /// the mean over a capture's markers, over fit_dof), mm; 0 when fit_dof is 0. At the robot's
  /// noise when the linear map explains the moves.
  double capture_rms_mm = 0.0;
};

/// Estimates the axes; nullopt when the moves of the captures in use do not span three
/// directions by at least `min_extent_mm` each. `noise` should hold the robot's prior (the
/// robot noise a rigid fit measures includes the axis errors); the 1-sigma figures use the
/// larger of it and what the linear fit leaves per capture.
std::optional<AxisDiagnostics> estimateGantryAxes(const HandEyeProblem& problem,
                                                  const ObservationIndex& index,
                                                  const std::vector<char>& use,
                                                  const NoiseModel& noise, double min_extent_mm);

/// The sensor's points shear with depth beyond the shear's noise (5 sigma) and beyond what any
/// gantry's squareness could make (0.2 deg: a gantry that positions to 0.05 mm is square to
/// 0.01-0.05 deg; a principal point 2 px off at fx 570 already shears 0.2 deg).
bool depthShearNotable(const AxisDiagnostics& axes);

/// `problem` with every robot position, contact and check mapped through the axes:
/// x -> robot_0 + U (x - robot_0), so that the solve runs in a metric, orthogonal base frame.
HandEyeProblem compensateGantryAxes(const HandEyeProblem& problem, const AxisDiagnostics& axes);

}  // namespace gantrycal::calib
