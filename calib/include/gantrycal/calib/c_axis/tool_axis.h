#pragma once
// The C axis of a gantry head that turns the tool only (issue 29, "sensor before C"): the sensor
// sits on the Z carriage, so tool_T_sensor is today's calibration, but the tool centre point
// circles the C axis, whose position and tilt nobody measures. Touching one fixed marker (or a
// few) with the TCP at several C angles measures them.
//
// Model, in the base frame. The controller's position p is where the TCP stands at C = 0. The C
// axis has the direction u (unit, near base +Z; the gantry's Z axis) and passes through p + a,
// with a perpendicular to u (a's part along u is no quantity: turning about u does not move it).
// A positive C angle turns right-handed about u, by s times the encoder's reading theta (s the
// encoder's scale: 1 exact; near -1: C counted the other way). At C = theta the TCP stands at
//
//   tcp(theta) = p + (I - Rot(u, s theta)) a
//              = p + a (1 - cos(s theta)) - (u x a) sin(s theta)                          (1)
//
// (Rodrigues' formula with a perpendicular to u). A touch k of a fixed marker m at base q_m,
// the robot at p_k and C at theta_k:
//
//   q_m = p_k + (I - Rot(u, s theta_k)) a                                                 (2)
//
// Unknowns: u (2: its tilt), a (2), s (1), and each marker's q_m (3). The TCP's offset from the
// axis at C = 0 is -a (its length, the radius the TCP circles at). The solve, in
// calib/src/c_axis/tool_axis.cpp:
//
//   1. input checks: finite values; at least `min_angles` distinct C angles, one marker touched at
//      3 or more, over at least `min_span_deg` of the circle (360 less its largest gap between
//      the angles; too_few_angles, span_too_small), from markers touched twice or more or whose
//      position is known (a marker of unknown position touched once fixes only its own q_m);
//   2. the TCP on the axis: when the touches' scatter about each marker's mean is what their noise
//      alone gives (sum of squares / sigma^2 within the `gate_probability` quantile of
//      chi-square(3 (K_m - 1)) summed over the markers), turning C does not move the TCP beyond
//      the noise and nothing needs calibrating (tool_on_axis);
//   3. a closed-form start: the plane of the circles (each marker's positions -p_k centred and
//      stacked, their least-spread direction: u), a circle fitted in it (Kasa 1976, the algebraic
//      fit) to the marker touched most, the angles on it against theta (s = +1 or -1, whichever
//      fits, then its slope), a from the circle's radius and phase;
//   4. maximum likelihood by Ceres over all of (2), each residual whitened by the touch's sigma
//      (contact and robot noise per axis), and the covariance of (tilt, a, s) (ceres::Covariance);
//   5. the residuals gated (chi-square at `gate_probability`): beyond it, the touch whose deletion
//      lowers the chi-square most (the axis fitted again without it, Cook 1977) is tested against
//      the others (its deletion statistic over their own scatter, never below the prior, against
//      F(3, their dof) at the gate's probability shared by the touches): standing out, it is named (touches_disagree: a wrong C angle, a marker
//      touched elsewhere, a moved marker); else touches that all scatter up to `max_scatter_factor`
//      times their noise, with 8 dof or more to measure it, are taken as that noisy (said in a
//      warning), and beyond that, or with fewer dof, they disagree. Every sigma is scaled by the
//      square root of the reduced chi-square when it is above 1 (Birge's ratio): never smaller
//      than the touches' scatter says;
//   6. warnings: a span under `advised_span_deg`, an encoder scale off beyond its noise, C
//      counted the other way.
//
// Pure maths on Eigen types, no I/O.
#include <gantrycal/calib/naming.h>

#include <Eigen/Core>

#include <string>
#include <utility>
#include <vector>

namespace gantrycal::calib {

/// One touch of a fixed marker with the TCP, the C axis at `c_deg`.
struct CAxisTouch {
  int marker = 0;  ///< which fixed point: touches of one marker id are of one point
  Eigen::Vector3d robot_mm = Eigen::Vector3d::Zero();  ///< the controller's position, base frame
  double c_deg = 0.0;  ///< the C encoder's reading, deg
};

struct ToolAxisOptions {
  double touch_sigma_mm = 0.03;  ///< a touch's repeatability, 1 sigma per axis
  double robot_sigma_mm = 0.01;  ///< a recorded robot position, 1 sigma per axis
  int min_angles = 4;            ///< distinct C angles needed (step 1)
  double min_span_deg = 90.0;    ///< their span needed, deg
  double advised_span_deg = 180.0;  ///< below it, a warning: the tilt is then less well determined
  /// Steps 2 and 5's quantile (with 8 touches of 0.03 mm a TCP 0.1 mm off the axis shows).
  double gate_probability = 0.999;
  /// Markers whose base position is known (e.g. from the sensor's calibration), by id: held fixed
  /// instead of fitted (3 unknowns fewer each).
  std::vector<std::pair<int, Eigen::Vector3d>> known_marker_base_mm;
  /// Distinct angles: readings closer than this are one angle, deg.
  double same_angle_deg = 0.01;
  /// How messages name a touch (naming.contact, by its index in the input; unset: "touch k+1")
  /// and a marker (naming.marker; unset: "marker 17").
  Naming naming;
  /// Step 5: touches scattering up to this many times their noise (none standing out, 8 dof or
  /// more to measure it) are taken as noisier than the prior; beyond it they disagree.
  double max_scatter_factor = 3.0;
};

enum class ToolAxisStatus {
  ok,
  invalid_input,     ///< a value not finite, no touch
  too_few_angles,    ///< fewer than min_angles distinct C angles on markers touched twice or more
  span_too_small,    ///< the angles span less than min_span_deg
  tool_on_axis,      ///< the TCP does not move when C turns: nothing to calibrate
  touches_disagree,  ///< the touches do not fit one C rotation (step 5)
  no_solution,       ///< the fit failed (a degenerate start)
};

const char* toolAxisStatusName(ToolAxisStatus status);

struct ToolAxisResult {
  ToolAxisStatus status = ToolAxisStatus::invalid_input;
  std::string message;  ///< why, and what to do, unless ok
  std::vector<std::string> warnings;
  bool ok() const { return status == ToolAxisStatus::ok; }

  /// The axis's direction u, base frame (unit; its z component positive).
  Eigen::Vector3d direction_base = Eigen::Vector3d::UnitZ();
  double tilt_deg = 0.0;        ///< the angle between u and base +Z
  double tilt_sigma_deg = 0.0;  ///< its 1 sigma (per axis of the tilt, RMS, when the tilt is within its noise)
  /// Where u leans, deg from base +X towards +Y (0 when there is no tilt).
  double tilt_azimuth_deg = 0.0;
  /// The TCP's offset from the axis at C = 0, base frame, mm: -a (perpendicular to u).
  Eigen::Vector3d offset_mm = Eigen::Vector3d::Zero();
  double radius_mm = 0.0;        ///< |offset_mm|: the circle the TCP turns on
  double radius_sigma_mm = 0.0;  ///< its 1 sigma
  double offset_sigma_mm = 0.0;  ///< 1 sigma of offset_mm per axis in the plane (RMS of the two)
  double encoder_scale = 1.0;    ///< s of (1)
  double encoder_scale_sigma = 0.0;
  /// Covariance of (tilt_x, tilt_y rad: u = exp([tilt_x, tilt_y, 0]x) e_z; a_1, a_2 mm along
  /// exp(...) e_x and e_y; s).
  Eigen::Matrix<double, 5, 5> covariance = Eigen::Matrix<double, 5, 5>::Zero();
  /// Each marker's fixed base position q_m, by the order the markers first appear in the touches.
  std::vector<int> markers;
  std::vector<Eigen::Vector3d> marker_base_mm;
  /// Per touch (in the input's order): (2)'s residual, p_k + tcp offset - q_m, mm (zero for a
  /// touch of a marker touched once: not used).
  std::vector<Eigen::Vector3d> residual_mm;
  std::vector<char> used;  ///< per touch: used in the fit
  double rms_mm = 0.0;     ///< the residuals' RMS length over the touches used
  double chi_square = 0.0;
  double chi_square_threshold = 0.0;
  int dof = 0;             ///< 3 touches - 5 - 3 markers not known
  int angles = 0;          ///< distinct C angles used
  double span_deg = 0.0;   ///< the part of the circle they cover: 360 less the largest gap between them
  /// The touches' scatter over their noise (sqrt of the reduced chi-square) when above 1, else 1:
  /// every sigma above is scaled by it (step 5).
  double touch_noise_factor = 1.0;
  /// The touch a refusal names (touches_disagree: the one standing out, else the worst), else the
  /// one farthest from the fit; -1 before step 5.
  int worst_touch = -1;
  /// touches_disagree: worst_touch stands out against the others (else no one touch explains it).
  bool touch_stands_out = false;

  /// Where the TCP stands at C = `c_deg`, from the controller's position: (1) less p, base, mm.
  Eigen::Vector3d tcpOffsetAt(double c_deg) const;
  /// The controller's position that puts the TCP on `target_base_mm` at C = `c_deg`.
  Eigen::Vector3d robotFor(const Eigen::Vector3d& target_base_mm, double c_deg) const {
    return target_base_mm - tcpOffsetAt(c_deg);
  }
  /// The covariance of tcpOffsetAt(c_deg) (mm^2, base), from `covariance` through the Jacobian of
  /// (1) with respect to (tilt_x, tilt_y, a_1, a_2, s) (exact, by Ceres' jets): the
  /// offset's, the tilt's and the encoder scale's errors turned by C. Zero at C = 0.
  Eigen::Matrix3d tcpOffsetCovariance(double c_deg) const;

  /// Rot(u, s c_deg): how C turns what it carries (base frame).
  Eigen::Matrix3d turnAt(double c_deg) const;
  /// Where a point carried by the turning part goes at C = `c_deg`, both relative to the
  /// controller's position: `w_mm` is where it is at C = 0, the result a + Rot(u, s c)(w - a)
  /// with a = -offset_mm (sensor_after_c.h (1): the sensor turns with the tool). At C = 0, w.
  Eigen::Vector3d carriedAt(const Eigen::Vector3d& w_mm, double c_deg) const;
  /// The covariance of carriedAt(w_mm, c_deg) from the axis's `covariance` alone (w held; exact
  /// Jacobian by Ceres' jets, as tcpOffsetCovariance). Zero at C = 0.
  Eigen::Matrix3d carriedCovariance(const Eigen::Vector3d& w_mm, double c_deg) const;
};

/// The C axis from the touches (the model above).
ToolAxisResult solveToolAxis(const std::vector<CAxisTouch>& touches, const ToolAxisOptions& options = {});

}  // namespace gantrycal::calib
