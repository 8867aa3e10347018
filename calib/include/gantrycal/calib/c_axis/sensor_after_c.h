#pragma once
// The C axis of a gantry head whose sensor turns with the tool (issue 29, "sensor after C"): the
// sensor and the TCP both sit on the part C turns, so every capture's sensor pose depends on its
// C angle, and the turns add what a translation-only gantry cannot give: the sensor's position
// across the axis from the captures alone.
//
// Model, in the base frame, in tool_axis.h's terms (the axis u through p + a, a perpendicular to
// u, a positive C turning right-handed about u by s theta; Rot_k = Rot(u, s theta_k)). The
// controller's position p is the TCP's at C = 0, and the tool frame at C = 0 is base_R_tool (B)
// as without an axis; tool_T_sensor = (R, t) is the sensor's pose in it at C = 0. A marker fixed
// in base at q_m, seen at sensor_p in capture k (the robot at p_k + d_k, d_k its recording error,
// C at theta_k):
//
//   q_m = p_k + d_k + a + Rot_k (B R sensor_p + v),   v = B t - a                          (1)
//
// and a touch of marker m with the TCP, the robot at p and C at phi (tool_axis.h (2)):
//
//   q_m = p + (I - Rot(u, s phi)) a                                                        (2)
//
// Write v = v_perp + lambda u. In (1) a + lambda u adds the same to every q_m: the captures alone
// (q_m free) give R, u, s and v_perp, the sensor's position across the axis, but not lambda nor
// a: the translation along the axis and the TCP's offset from it come from the touches (the
// limitation HALCON's SCARA hand-eye and Ulrich & Steger 2016 state for the 4-DOF hand-eye;
// one touch fixes them here, where they leave it to a later measurement). Without a touch the
// solve says so (translation_fixed false, status insufficient_data), never sets them to 0.
//
// The solve (calib/src/c_axis/sensor_after_c.cpp):
//
//   1. input checks; the captures with markers by C angle (`min_angles` distinct, two of them a
//      turn of `min_turn_deg` to 180 - `min_turn_deg` apart);
//   2. a start: the rotation at the C angle whose captures move in two non-parallel directions
//      (eye_in_hand/rotation.h, the captures most numerous first), the markers' base positions
//      from it (up to a common shift), every other angle's sensor pose by a rigid fit to them
//      (Umeyama 1991); the relative turns give u (their rotation vectors) and s (their angles
//      against the readings, C counted either way; turns within the noise: the sensor is before
//      C, refused), the turns' translations v_perp (linear), the contacts a and lambda (linear);
//   3. maximum likelihood by Ceres over (1), (2) and a prior on each d_k (robot_sigma_mm), every
//      marker's q_m a parameter; the sensor's noise measured from the residuals (noise.h's
//      noiseLevel: the prior unless the data reject it, then Student's allowance) and the fit
//      repeated at that level;
//   4. the captures: first a quick look at the whole fit (a capture whose reduced chi-square,
//      its markers' and its d_k's prior, is beyond `capture_outlier_factor` squared times the
//      others' and their F quantile), then each capture left out and the others refitted (Cook
//      1977): its markers' mean offset from where the others put them tests its robot position
//      (chi-square(3)), their spread about it its C angle and its markers (F(3N - 3, inf), and
//      beyond `capture_outlier_factor` squared), each at `gate_probability` shared by the
//      captures and against the other captures' median; one that stands out is named
//      (capture_disagrees: its C angle or robot position is not the one it was taken at). The
//      same offsets measure the robot's noise (noise.h's rule; the fit repeated at it when the
//      data reject the prior). The contacts: their chi-square against 3 (K - 1) dof; beyond it
//      the worst is named (contacts_disagree) unless they scatter up to `max_scatter_factor`
//      with 8 dof or more: then every touch is taken as that noisy (Birge's ratio: the touches'
//      sigma widened, said in a warning, and the fit repeated);
//   5. the covariance (ceres::Covariance) of tool_T_sensor (theta, t) in the tool frame and of
//      the axis (tilt, a, s: ToolAxisResult's); the checks at their own C angles, their
//      expected error from the joint covariance of the check's marker and the axis, the touch's
//      noise (as the contacts'), the marker's bias and check_covariance_mm2 (check_gate.h);
//   6. the encoder check: per C angle the turn the sensor saw against the reading (AngleRow), and
//      warnings for a scale off beyond its noise or C counted the other way.
//
// The robot frame's handedness (eye_in_hand/handedness.h): a mirrored frame (a Z counted
// downwards, an inverted X or Y) turns the moves at one C angle into their mirror image, which
// moves in one plane fit as well as the truth (a reflection in a plane is a rotation), and the
// turns then look counted the other way. Step 1 tests the moves of every C angle whose captures
// span 3 directions (move_consistency.h's mirror hypothesis; moves that disagree otherwise, no
// one capture explaining it, are tested for a sensor whose points shear with depth, as the
// translation-only solve does, issue 26); step 5b, with the translation fixed, refuses a TCP
// behind the board at any capture (the head touches the board from the sensor's side; the TCP and
// the sensor turn together, so their relative pose is the same at every C angle).
//
// Pure maths on Eigen types, no I/O.
#include "gantrycal/calib/c_axis/tool_axis.h"
#include "gantrycal/calib/common/calibration.h"
#include "gantrycal/calib/eye_in_hand/handedness.h"
#include "gantrycal/calib/eye_in_hand/problem.h"

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

namespace gantrycal::calib {

/// The eye-in-hand problem with a C angle per capture, contact and check (deg, the encoder's
/// reading). Contacts and checks are the controller's positions as touched (not corrected for the
/// C axis: the solve applies the axis itself), check_covariance_mm2 only what else they carry.
struct SensorAfterCProblem {
  HandEyeProblem hand_eye;
  std::vector<double> capture_c_deg;  ///< per hand_eye.robot_mm
  std::vector<double> contact_c_deg;  ///< per hand_eye.contacts
  std::vector<double> check_c_deg;    ///< per hand_eye.checks
};

struct SensorAfterCOptions : CalibrationOptions {
  /// Distinct C angles among the captures (step 1): 3, so that the encoder's scale is checked by
  /// more than the one turn that measures it (with two, a misread angle is the scale).
  int min_angles = 3;
  /// Two of them this far from the same or the opposite direction (a turn between min_turn_deg
  /// and 180 - min_turn_deg, mod 360): a half turn alone cannot tell which way C counts.
  double min_turn_deg = 20.0;
  double advised_turn_deg = 60.0; ///< below it, a warning: the axis is then less well determined
  double same_angle_deg = 0.01;   ///< readings closer than this are one angle
  double gate_probability = 0.999;  ///< step 4's tests
  /// Step 4: a capture whose reduced chi-square is beyond this factor squared times the others'
  /// (and beyond the F quantile) is named: far beyond a sensor that is noisier at some stops.
  double capture_outlier_factor = 2.0;
  /// Step 4: contacts scattering up to this many times their noise (with 8 dof or more to
  /// measure it) are taken as that noisy (said in a warning); beyond it they disagree.
  double max_scatter_factor = 3.0;
  int max_iterations = 100;
};

/// Which of the solve's refusals (Calibration::status gives its class).
enum class AfterCReason {
  none,
  invalid_input,          ///< a value not finite, sizes that do not match (invalid_input)
  too_few_angles,         ///< fewer than min_angles C angles, or none min_turn_deg apart (insufficient_data)
  no_rotation,            ///< no C angle with moves in two non-parallel directions (degenerate_motion)
  angle_unshared,         ///< an angle's captures share fewer than 3 markers with the others (insufficient_data)
  not_about_z,            ///< the turns seen are not about one axis near the gantry's Z (inconsistent_moves)
  sensor_not_turning,     ///< the sensor does not turn with C: it sits before C (inconsistent_moves)
  translation_unfixed,    ///< no contact seen by the sensor: the translation not given (insufficient_data)
  capture_disagrees,      ///< one capture stands out (step 4; inconsistent_moves)
  contacts_disagree,      ///< the contacts disagree beyond their noise (no_contact_consensus)
  no_solution,            ///< the fit failed (insufficient_data)
  mirrored_frame,         ///< the robot's frame mirrored against the sensor's (step 1 or 5b; mirrored_frame)
  depth_shear,            ///< the sensor's points shear with depth, told at one C angle (steps 1 and 4; inconsistent_moves)
};

const char* afterCReasonName(AfterCReason reason);

/// Step 6's row: one C angle.
struct AngleRow {
  double c_deg = 0.0;             ///< the reading
  std::vector<int> captures;      ///< at it
  /// The turn the sensor saw from the first angle's pose (start of step 2), deg about u, against
  /// s times the reading's difference: residual_deg = seen - s (c - c_first), wrapped.
  double seen_turn_deg = 0.0;
  double residual_deg = 0.0;
};

/// Where a sensor after C puts what it sees, from what calibration.yaml holds of the solve: the
/// pose at C = 0, the axis and their joint covariance (pipeline/export.h's locate reads it back).
struct TurningSensor {
  Eigen::Matrix3d base_R_tool = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d tool_R_sensor = Eigen::Matrix3d::Identity();  ///< R of (1), at C = 0
  Eigen::Vector3d tool_t_sensor_mm = Eigen::Vector3d::Zero();    ///< t of (1)
  ToolAxisResult axis;  ///< direction_base, offset_mm (= -a), encoder_scale
  /// The joint covariance of (theta rad: R's error exp([theta]x) R, tool frame; tilt_x, tilt_y rad
  /// and a_1, a_2 mm as ToolAxisResult::covariance's; s; v_1, v_2 mm: v = B t - a along e_1, e_2;
  /// v_along mm: along u). Zero: not known.
  Eigen::Matrix<double, 11, 11> covariance = Eigen::Matrix<double, 11, 11>::Zero();

  /// (1) less the robot's position: where a point seen at `sensor_mm` with C at `seen_c_deg` is,
  /// a + Rot(u, s c) (B (R p + t) - a); less the TCP's offset at `reach_c_deg` when given (what
  /// the controller's position must be for the TCP on it at that angle, tool_axis.h (1)).
  Eigen::Vector3d locate(const Eigen::Vector3d& sensor_mm, double seen_c_deg,
                         std::optional<double> reach_c_deg = std::nullopt) const;
  /// Its covariance from `covariance` (exact Jacobian by Ceres' jets; the sensor's and the
  /// robot's own noise on this point not included).
  Eigen::Matrix3d locateCovariance(const Eigen::Vector3d& sensor_mm, double seen_c_deg,
                                   std::optional<double> reach_c_deg = std::nullopt) const;
};

struct SensorAfterCResult : Calibration {
  SensorAfterCResult() { frame = TargetFrame::tool; }

  AfterCReason reason = AfterCReason::none;
  Eigen::Matrix3d base_R_tool = Eigen::Matrix3d::Identity();  ///< the problem's, for baseOffsetSensorAt
  /// The axis (tool_axis.h's fields and covariance; its status ok once step 5 has run; its
  /// `markers` and touch tables stay empty). When translation_unfixed its tilt and encoder scale
  /// are set, its offset is not measured (status no_solution, offset 0, not to be used), and
  /// `uncertainty` is unset (the translation along the axis has none).
  ToolAxisResult axis;
  /// lambda and a come from a touch. False (no contact seen): translation_mm and axis.offset_mm
  /// are NaN (the part along the axis and, across it, the TCP's offset are not measured); the
  /// rotation, the axis's tilt and scale and sensor_offset_from_axis_mm hold.
  bool translation_fixed = false;
  /// The sensor frame's origin across the axis at C = 0, base, mm: v_perp (the radius it turns on).
  Eigen::Vector3d sensor_offset_from_axis_mm = Eigen::Vector3d::Zero();
  double sensor_radius_mm = 0.0;
  std::vector<AngleRow> angles;  ///< per distinct C angle, ascending
  double span_deg = 0.0;         ///< the largest turn between two of them (mod 360, at most 180)
  /// The largest distance of a turn between two of them from 0 and 180 deg (step 1: at least
  /// min_turn_deg).
  double turn_deg = 0.0;
  /// The residuals of (1) per observation (predicted q_m - fitted q_m, base, mm; 0 for a marker
  /// seen once), their RMS, and per capture its RMS; per capture the fitted recording error d_k.
  std::vector<Eigen::Vector3d> observation_residual_mm;
  double rms_mm = 0.0;
  std::vector<double> capture_rms_mm;
  std::vector<Eigen::Vector3d> robot_correction_mm;
  int worst_capture = -1;  ///< the capture with the largest reduced chi-square (step 4)
  double chi_square = 0.0;  ///< of the whole fit, at the noise used
  int dof = 0;
  /// The touches' scatter over their noise (sqrt of their reduced chi-square) when above 1,
  /// else 1: the covariance is scaled by it.
  double touch_noise_factor = 1.0;
  /// The markers' fitted base positions (ids ascending, markers seen twice or touched).
  std::vector<int> markers;
  std::vector<Eigen::Vector3d> marker_base_mm;
  int iterations = 0;

  /// The sensor's pose in the tool frame at C = 0 turned to C = `c_deg`: base_T_sensor less the
  /// robot's position, i.e. p_base = robot + (result of this) * p_sensor.
  Eigen::Isometry3d baseOffsetSensorAt(double c_deg) const;

  /// The joint covariance of the pose and the axis (TurningSensor::covariance's parameters), set
  /// with `uncertainty` (zero without it).
  Eigen::Matrix<double, 11, 11> joint_covariance = Eigen::Matrix<double, 11, 11>::Zero();
  /// The result as a TurningSensor (its pose, axis and joint covariance).
  TurningSensor turningSensor() const;

  /// The robot frame's handedness against the sensor's, from the moves (step 1): a C angle's
  /// captures move in 3 directions and agree as given while their mirror would not (a mirror
  /// image is refused, mirrored_frame).
  bool handedness_from_moves = false;
  /// Step 5b (handedness.h): the TCP on the sensor's side of the board at every capture (the TCP
  /// and the sensor turn together, so in the sensor's frame the TCP is at -R^T t at every C
  /// angle); checked only with the translation fixed. Not ok: refused, mirrored_frame. Neither
  /// this decisive nor handedness_from_moves: a warning (handedness_unverified).
  HeadSide head_side;
  /// Step 1: x and y per mm of z by which the sensor's points shear with depth (a depth map's
  /// principal point off, or the gantry's Z off square: eye_in_hand/diagnostics.h,
  /// AxisDiagnostics::depth_shear), from the moves at a C angle whose captures span 3 directions,
  /// beyond its noise and fitting them at the robot's usual noise. Refused (depth_shear) where
  /// those moves disagree with what the sensor saw, or where step 4 would name one of those
  /// captures instead; else a warning (depth_shear) with the result.
  std::optional<Eigen::Vector2d> depth_shear;
  /// Step 1 tested a shear with depth with degrees of freedom to spare (5 or more captures at a C
  /// angle spanning 3 directions, their moves agreeing) and found none beyond its noise there nor
  /// at any other angle.
  bool depth_shear_tested = false;
};

/// The sensor-after-C solve (the model above). Never throws on bad data.
SensorAfterCResult solveSensorAfterC(const SensorAfterCProblem& problem, const SensorAfterCOptions& options = {});

}  // namespace gantrycal::calib
