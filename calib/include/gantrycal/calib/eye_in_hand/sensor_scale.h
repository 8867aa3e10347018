#pragma once
// The robot as the ruler: the sensor's metric scale measured against the robot's moves.
//
// A structured-light sensor whose own calibration is off by a factor measures every length
// between two points that much too long or short. With measured = S * true (S the sensor's
// stretch in its own frame, symmetric; S = s I for a uniform scale error), (2) of rotation.h
// becomes
//
//   base_R_tool * R * C * (sensor_p_jb - sensor_p_ja) = -(robot_b - robot_a),   C = S^-1    (5)
//
// so the rigid solve sees a residual that grows with the move and takes it for robot noise, and
// the translation moves by (C - I) times the working distance (0.5 % at 400 mm: 2 mm). The
// rotation is unaffected by a uniform scale.
//
// Uniform (moves in >= 2 directions): with a_o the centred sensor points and b_o the centred
// robot side of (3) (rotation.h), the least-squares scale for the rotation R is Umeyama's
// [S. Umeyama, IEEE TPAMI 13(4), 1991, eq. (42)]
//
//   c = sum_o w_o b_o . (R a_o) / sum_o w_o |a_o|^2,   sensor_vs_robot = 1 / c.             (6)
//
// Its variance from the sensor noise (independent per observation, sigma_s^2 / w_o per axis)
// and the robot noise (shared by the observations of one capture k, sigma_r^2 per axis):
//
//   var(c) = (c^2 sigma_s^2 sum_o w_o |a_o|^2 + sigma_r^2 sum_k |sum_{o in k} w_o a_o|^2) / D^2,
//   D = sum_o w_o |a_o|^2.                                                                   (7)
//
// Full stretch (moves spanning 3 directions): the linear map G = R C of (5) by least squares,
// G = H A^-1 with H = sum w b a^T (displacementCrossCovariance) and A = sum w a a^T, and its
// polar decomposition G = R C (C symmetric positive definite). Along each principal direction
// u of C, (7) with a_o replaced by its component along u gives the direction's sigma.
//
// Depth-axis model (moves spanning 3 directions): a structured-light sensor's own calibration
// errs mostly in depth, so C = diag(l, l, z) in the sensor frame (z the optical axis), fitted
// with its rotation by alternating least squares (sensor_scale.cpp). Its two factors' sigmas
// are (7) with a_o replaced by its lateral part and its depth part.                        (8)
//
// The robot is the trusted ruler: a gantry's own axis scale errors (AxisDiagnostics) cannot be
// told apart from the sensor's and are part of this measurement.
#include "gantrycal/calib/common/noise.h"
#include "gantrycal/calib/eye_in_hand/observation_index.h"
#include "gantrycal/calib/eye_in_hand/problem.h"

#include <Eigen/Core>

#include <optional>
#include <vector>

namespace gantrycal::calib {

/// What the solve does with the sensor's scale.
enum class SensorScaleMode {
  automatic,  ///< "auto": measure; correct when it differs from 1 beyond its noise (full
              ///< stretch when the moves span 3 directions and it is anisotropic beyond noise)
  uniform,    ///< as automatic, but only ever a uniform factor
  fixed,      ///< the rigid model: the sensor is trusted; a scale beyond noise fails the solve
};
const char* sensorScaleModeName(SensorScaleMode mode);  ///< "auto", "uniform", "fixed"
std::optional<SensorScaleMode> parseSensorScaleMode(const char* text);

struct SensorScaleOptions {
  SensorScaleMode mode = SensorScaleMode::automatic;
  /// The scale differs from 1 (or the stretch from uniform) when it is this many sigma off
  /// (5: the robot noise the sigma rests on is measured from few captures, and may be low; with
  /// 3 captures the uniform factor's test is a t(2) one, P(|t_2| > 5) = 3.8 % at most),
  double significance_sigma = 5.0;
  /// and at least this much (relative): below it no cell's result changes measurably
  /// (2e-4 at 400 mm is 0.08 mm).
  double min_relative_error = 2e-4;
  /// A principal stretch counts as different from the others only beyond this too (0.25 %): the
  /// markers' depth along the optical axis carries small biases of its own that a Z move shows.
  double min_anisotropy = 2.5e-3;
};

struct SensorScale {
  bool measured = false;  ///< false: no capture pair moved measurably (nothing below is set)
  /// Uniform: how long the sensor measures a length the robot moved, 1 = exact (0.995: 0.5 %
  /// short), and its 1 sigma.
  double sensor_vs_robot = 1.0;
  double sigma = 0.0;
  bool significant = false;  ///< sensor_vs_robot differs from 1 beyond noise (options)

  /// Full stretch S (measured = S * true, sensor frame), when the moves span 3 directions.
  bool full_measured = false;
  Eigen::Matrix3d stretch = Eigen::Matrix3d::Identity();
  Eigen::Vector3d principal = Eigen::Vector3d::Ones();         ///< eigenvalues of S, ascending
  Eigen::Vector3d principal_sigma = Eigen::Vector3d::Zero();   ///< their 1 sigma
  Eigen::Matrix3d principal_axes = Eigen::Matrix3d::Identity(); ///< columns, sensor frame
  bool anisotropic = false;  ///< the principal values differ from their mean beyond noise
  /// The full stretch's noise could be measured: its 6 parameters leave the robot level >= 3
  /// degrees of freedom (4+ moves spanning 3 directions). Untested, it is only reported.
  bool full_tested = false;

  /// The depth-axis model (8): S = diag(l, l, d) in the sensor frame, a lateral stretch and one
  /// along the optical axis, measured with the full stretch. `depth_axis_explains`: the full
  /// stretch agrees with it within noise along its principal directions; the anisotropic
  /// correction is then this model's (2 parameters measured with less noise than 6).
  bool depth_axis_measured = false;
  Eigen::Vector2d depth_axis_stretch = Eigen::Vector2d::Ones();  ///< (lateral, along the optical axis)
  Eigen::Vector2d depth_axis_sigma = Eigen::Vector2d::Zero();    ///< their 1 sigma
  bool depth_axis_explains = false;

  /// The noise the uniform factor's sigma rests on, measured on the corrected data with its
  /// parameter's dof taken off the robot's and chosen as noiseLevel does (noise.h): the prior
  /// tested from nu >= 3 dof, Student's allowance when rejected, else max(prior, measured); with
  /// nu = 2 (3 captures) max(prior, measured), the allowance being infinite there.
  double sensor_sigma_mm = 0.0;
  double robot_sigma_mm = 0.0;
  /// The dof robot_sigma_mm was measured from (0: the prior alone). 2 (3 captures): the sigma is
  /// a t(2) variable's scale, with no finite allowance, and may be small (the solve says so).
  int robot_dof = 0;
  int observations = 0;
  int captures = 0;

  /// C = S^-1 (uniform: I / sensor_vs_robot; with `use_full`, the depth-axis model's inverse
  /// when it explains the full stretch, else the full stretch's inverse).
  Eigen::Matrix3d correction(bool use_full) const;
};

/// Measures the sensor's scale from the displacements of `problem` for the rotation
/// `tool_R_sensor` (the rigid fit's), with observation weights `weights` (obs weight times the
/// robust weight; 0 leaves one out). `prior` gives the noise floors of (7).
SensorScale estimateSensorScale(const HandEyeProblem& problem, const ObservationIndex& index,
                                const Eigen::Matrix3d& tool_R_sensor, const std::vector<double>& weights,
                                const NoiseModel& prior, const SensorScaleOptions& options = {});

/// `problem` with every observation's sensor point corrected: sensor_mm -> C * sensor_mm.
HandEyeProblem correctSensorPoints(const HandEyeProblem& problem, const Eigen::Matrix3d& correction);

/// How far the translation of a rigid solve moves when the sensor's points are corrected by C:
/// |tool_R_sensor (C - I) p| for the mean sensor point p of the observations (mm).
double uncorrectedTranslationShiftMm(const HandEyeProblem& problem, const Eigen::Matrix3d& tool_R_sensor,
                                     const Eigen::Matrix3d& correction);

}  // namespace gantrycal::calib
