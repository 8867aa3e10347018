#pragma once
// The result of a calibration, whatever the mounting: what the runner, the reports, batch,
// regress, export and locate read, without knowing which solve made it (eye_in_hand/hand_eye.h's
// SolveResult and eye_to_hand/eye_to_hand.h's EyeToHandResult both are one, with the diagnostics
// of their own family beside it).
//
// The transform is named as the project names frames (a_T_b maps points of frame b into frame
// a, Sophus' convention): tool_T_sensor for a sensor on the gantry head, base_T_sensor for one
// fixed above the work area; `frame` says which, and transformName() spells it.
#include "gantrycal/calib/common/check_gate.h"
#include "gantrycal/calib/common/noise.h"
#include "gantrycal/calib/common/observations.h"
#include "gantrycal/calib/naming.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace gantrycal::calib {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// The frame the calibration maps sensor points into.
enum class TargetFrame {
  tool,  ///< tool_T_sensor: p_tool = R * p_sensor + t (eye in hand)
  base,  ///< base_T_sensor: p_base = R * p_sensor + t (eye to hand)
};

/// How a calibration ended. One vocabulary for both mountings: a status means the same whichever
/// solve gives it; those of one mounting only say so.
enum class Status {
  ok,
  invalid_input,          ///< malformed problem (bad capture index, NaN, duplicate observation...)
  insufficient_data,      ///< too few captures, shared markers or usable contacts
  units_mismatch,         ///< the sensor's lengths and the robot's disagree by a unit's factor
  degenerate_motion,      ///< eye in hand: the moves do not determine the rotation (collinear, too short)
  collinear_touches,      ///< eye to hand: the touched markers lie on (or nearly on) one line
  no_contact_consensus,   ///< the contacts disagree and no set of them agrees
  sensor_scale_mismatch,  ///< eye in hand: SensorScaleMode::fixed, and the sensor's scale is off
  checks_disagree,        ///< the checks' errors are inconsistent with the predicted error (check_gate.h)
  inconsistent_moves,     ///< eye in hand: robot moves and what the sensor saw disagree (move_consistency.h)
  board_moved,            ///< eye to hand: a capture sees the board elsewhere than the others
  mirrored_frame,         ///< the robot's (or the touches') frame mirrored against the sensor's: an axis counted the other way
};

/// Whether a failure is the input's fault (exit 2: a setting or a file to correct) rather than
/// the data's disagreeing (exit 1): malformed input, units, a mirrored frame.
bool isBadInput(Status status);

/// "ok", "invalid_input", ... (report.json's solve.status).
const char* statusName(Status status);

/// What a failure or a warning is about, by index, so that a caller can point at it without
/// reading the message: captures, contacts and checks index the problem's vectors, markers are
/// ids.
struct Concerns {
  std::vector<int> captures;
  std::vector<int> markers;
  std::vector<int> contacts;
  std::vector<int> checks;
  int observation = -1;  ///< index into the problem's observations, -1: none

  bool empty() const {
    return captures.empty() && markers.empty() && contacts.empty() && checks.empty() && observation < 0;
  }
};

/// What a warning is about: a caller acts on the kind, a person reads the message.
enum class WarningKind {
  capture_unshared,        ///< a capture shares no marker with another: not used for the rotation
  capture_left_out,        ///< one capture disagreed with the others alone and was left out
  paper_captures,          ///< the published method uses captures 0-2 only
  paper_moves,             ///< the published method: moves not orthogonal, parallel, or no shared marker
  units_scale,             ///< the sensor's and the robot's lengths differ beyond noise (not a unit)
  units_not_checked,       ///< the moves are too short to compare the units
  rotation_fit_fallback,   ///< the robust rotation fit did not converge: plain least squares
  rotation_outliers,       ///< observations left out of the rotation
  outlier_captures,        ///< most markers of a capture disagree with the other captures
  sensor_corrected,        ///< the sensor's scale was off and is corrected
  gantry_axes,             ///< the gantry's axes are off in scale or squareness (not compensated)
  axes_not_compensated,    ///< compensate_axes was asked, the moves do not allow it
  axes_compensated,        ///< solved in the axes-corrected base frame
  contact_unseen,          ///< a contact's marker is seen in no capture
  contact_left_out,        ///< a contact disagrees with the others and is left out
  best_effort,             ///< no consensus among the contacts: a best-effort translation
  single_contact,          ///< the translation rests on one contact
  few_contacts,            ///< too few contacts for a bad touch among them to be found
  few_noise_dof,           ///< a noise level from few degrees of freedom: the 1 sigma may be small
  refinement_limit,        ///< the joint refinement stopped at its iteration limit
  refinement_failed,       ///< the joint refinement failed: the closed-form result
  check_unseen,            ///< a check's marker is seen in no capture
  checks_accepted,         ///< the checks disagree; accepted (accept_check_failures)
  sensor_vs_touches,       ///< eye to hand: the sensor's scale against the touched markers
  handedness_unverified,   ///< the data cannot show a robot (or touch) axis that counts the other way
  c_encoder,               ///< a C axis: its encoder's scale is off, or C counts the other way
  c_turn_small,            ///< a C axis: the angles are too close together to determine it well
  contacts_scatter,        ///< the contacts scatter beyond their noise, none standing out: all taken as that noisy
  depth_shear,             ///< the moves fit a sensor whose points shear with depth (sensor after C)
};

/// "capture_unshared", ... (report.json's warnings keep their messages; the kind is additive).
const char* warningKindName(WarningKind kind);

struct Warning {
  WarningKind kind = WarningKind::capture_unshared;
  std::string message;
  Concerns concerns;
};

/// 1-sigma uncertainty of the result, in the target frame (tool or base).
struct Uncertainty {
  double rotation_deg = 0.0;  ///< RMS rotation angle error, sqrt(trace) of the theta block
  Eigen::Vector3d rotation_axis_deg = Eigen::Vector3d::Zero();  ///< about the frame's x, y, z
  Eigen::Vector3d translation_mm = Eigen::Vector3d::Zero();     ///< along x, y, z
  Matrix6d covariance = Matrix6d::Zero();  ///< (theta rad, t mm)
};

/// The 1 sigma of a (theta rad, t mm) covariance (both solves).
Uncertainty uncertaintyOf(const Matrix6d& covariance);

/// One contact's row: how it fits the solution. Both solves fill the first part; each its own
/// view of the disagreement.
struct ContactResult {
  int contact = 0;   ///< index into the problem's contacts
  int marker = 0;
  int captures = 0;  ///< captures where its marker is seen (0: unusable)
  bool inlier = false;
  Eigen::Vector3d residual_mm = Eigen::Vector3d::Zero();  ///< predicted - touched base position, mm
  double residual_norm_mm = 0.0;
  /// Its disagreement with the solution, mm and in units of its sigma (eye in hand: its own t
  /// against the consensus t; eye to hand: its residual, Mahalanobis in 3D).
  double disagreement_mm = 0.0;
  double disagreement_sigma = 0.0;
  // Eye in hand only.
  Eigen::Vector3d tool_t_sensor_mm = Eigen::Vector3d::Zero();  ///< its own estimate of t
  int agrees_with = 0;      ///< number of other contacts it agrees with
  double nearest_mm = 0.0;  ///< distance to the nearest other contact's estimate
  // Eye to hand only.
  Eigen::Vector3d predicted_mm = Eigen::Vector3d::Zero();  ///< base position by the solution
};

/// The sensor's own scale, when the solve corrected it: apply to the sensor's points first,
/// p = matrix * p_sensor, then the transform.
struct SensorCorrection {
  bool applied = false;
  bool full = false;  ///< direction-dependent (depth-axis model or full stretch); false: a uniform factor
  Eigen::Matrix3d matrix = Eigen::Matrix3d::Identity();
  double sigma = 0.0;  ///< 1 sigma of the (mean) factor
  double uncorrected_translation_shift_mm = 0.0;  ///< what the correction moved t by, about
};

/// The options both solves share (SolveOptions and EyeToHandOptions derive from it).
struct CalibrationOptions {
  NoiseModel noise;  ///< priors (noise.h)
  /// Contacts agree within this many sigma (eye in hand: their own translations, translation.h;
  /// eye to hand: their residuals, Mahalanobis in 3D).
  double consensus_threshold_sigma = 4.5;
  /// When the checks disagree with the result beyond their predicted error (check_gate.h): false
  /// (default) stops with checks_disagree, keeping the solution and the check table; true
  /// returns ok with a checks_accepted warning.
  bool accept_check_failures = false;
  double check_total_probability = 0.999;    ///< CheckGateOptions::total_probability
  double check_single_probability = 0.9999;  ///< CheckGateOptions::single_probability
  Naming naming;  ///< how messages and warnings name captures, markers, contacts, checks
};

struct Calibration {
  TargetFrame frame = TargetFrame::tool;
  /// "tool_T_sensor" or "base_T_sensor".
  const char* transformName() const { return frame == TargetFrame::tool ? "tool_T_sensor" : "base_T_sensor"; }

  Status status = Status::insufficient_data;
  std::string message;  ///< on failure: what is wrong and what to do
  Concerns concerns;    ///< on failure: what the message names

  /// The transform: p_frame = rotation * p_sensor + translation_mm (of corrected sensor points
  /// when sensor_correction.applied). Set when ok; the rotation also on the failures that come
  /// after it (each solve says which).
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation_mm = Eigen::Vector3d::Zero();
  Eigen::Isometry3d transform() const;
  std::optional<Uncertainty> uncertainty;

  bool best_effort = false;            ///< the translation is a best effort without consensus
  bool translation_redundant = false;  ///< false: a bad touch among the contacts would not be found
  NoiseReport noise;                   ///< the noise levels the 1 sigma uses (priors, measured)
  SensorCorrection sensor_correction;

  std::vector<ContactResult> contacts;  ///< one row per contact, in input order
  std::vector<int> outlier_contacts;    ///< contacts left out

  std::vector<CheckResult> checks;  ///< one row per check, in input order
  double check_mean_mm = 0.0;       ///< over the checks whose marker is seen
  double check_max_mm = 0.0;
  double check_expected_mm = 0.0;   ///< mean of the checks' expected_error_mm
  std::optional<CheckGate> check_gate;  ///< set when the solve got as far as the checks

  std::vector<Warning> warnings;
  /// The warnings' messages, in order.
  std::vector<std::string> warningMessages() const;

  bool ok() const { return status == Status::ok; }
};

/// A solve's prediction of a check's touched marker in base: where it puts it and the
/// prediction's covariance (mm^2, without the touch's own noise).
struct CheckPrediction {
  Eigen::Vector3d base_mm = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance_mm2 = Eigen::Matrix3d::Zero();
  int captures = 0;  ///< captures where its marker is seen
};

/// One row per check into `result.checks` (and their mean, max and expected error): `predict`
/// gives the solve's prediction of a marker, nullopt when it is not seen (the check is then named
/// in a check_unseen warning and not evaluated). A check's expected error is
/// sqrt(trace(covariance) + 3 contact_sigma^2): the prediction's and the touch's noise.
/// `measured_covariance_mm2` (one per check, or empty): what a check's own base position carries
/// beyond the touch's noise (a correction applied to it, e.g. a C axis's), added to its predicted
/// covariance.
void evaluateChecks(const std::vector<TouchedMarker>& checks, const Naming& naming, double contact_sigma_mm,
                    const std::function<std::optional<CheckPrediction>(int marker)>& predict,
                    Calibration& result, const std::vector<Eigen::Matrix3d>& measured_covariance_mm2 = {});

/// The checks' gate (check_gate.h) on `result.checks` (the rows of `checks`, the problem's
/// touched markers), for either mounting, with the options' probabilities and `contact_sigma_mm`
/// (the touch noise the solve used): the gate in result.check_gate; when the checks disagree,
/// checks_disagree naming the worst of them (the transform and every table kept for the report)
/// or, with accept_check_failures, a checks_accepted warning. `what_to_check` is the mounting's own
/// causes of checks that are off as a whole ("check the contacts' marker indices and units, and
/// that the board did not move"). False when the calibration stops here.
bool gateCalibrationChecks(const std::vector<TouchedMarker>& checks, const CalibrationOptions& options,
                           double contact_sigma_mm, const std::string& what_to_check, Calibration& result);

}  // namespace gantrycal::calib
