// The sensor that turns with the tool: calib/include/gantrycal/calib/c_axis/sensor_after_c.h.
#include "gantrycal/calib/c_axis/sensor_after_c.h"
#include "gantrycal/calib/angles.h"
#include "gantrycal/calib/common/geometry.h"
#include "gantrycal/calib/common/statistics.h"
#include "gantrycal/calib/eye_in_hand/move_consistency.h"
#include "gantrycal/calib/eye_in_hand/observation_index.h"
#include "gantrycal/calib/eye_in_hand/rotation.h"

#include "c_axis/axis_model.h"
#include "eye_in_hand/depth_shear.h"
#include "common/text.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>

namespace gantrycal::calib {

const char* afterCReasonName(AfterCReason reason) {
  switch (reason) {
    case AfterCReason::none: return "none";
    case AfterCReason::invalid_input: return "invalid_input";
    case AfterCReason::too_few_angles: return "too_few_angles";
    case AfterCReason::no_rotation: return "no_rotation";
    case AfterCReason::angle_unshared: return "angle_unshared";
    case AfterCReason::not_about_z: return "not_about_z";
    case AfterCReason::sensor_not_turning: return "sensor_not_turning";
    case AfterCReason::translation_unfixed: return "translation_unfixed";
    case AfterCReason::capture_disagrees: return "capture_disagrees";
    case AfterCReason::contacts_disagree: return "contacts_disagree";
    case AfterCReason::no_solution: return "no_solution";
    case AfterCReason::mirrored_frame: return "mirrored_frame";
    case AfterCReason::depth_shear: return "depth_shear";
  }
  return "unknown";
}

Eigen::Isometry3d SensorAfterCResult::baseOffsetSensorAt(double c_deg) const {
  // (1) without q_m: p_base - p = a + Rot (B R p_sensor + v), v = B t - a.
  const Eigen::Vector3d a = -axis.offset_mm;
  const Eigen::AngleAxisd turn(axis.encoder_scale * radFromDeg(c_deg), axis.direction_base);
  Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
  x.linear() = turn.toRotationMatrix() * base_R_tool * rotation;
  x.translation() = a + turn * (base_R_tool * translation_mm - a);
  return x;
}

namespace {

/// TurningSensor's (1) over its covariance's parameters (theta, tilt, a, s, v_perp, v_along), at
/// the point `rx` = R p (tool frame), templated for Ceres' jets.
template <typename T>
void locateModel(const Eigen::Matrix3d& base_R_tool, const Eigen::Vector3d& rx, double seen_rad, double reach_rad,
                 bool reach, const T* theta, const T* tilt, const T* a, const T* scale, const T* vperp,
                 const T* along, T* out) {
  const T x[3] = {T(rx.x()), T(rx.y()), T(rx.z())};
  T y[3];
  ceres::AngleAxisRotatePoint(theta, x, y);
  T e1[3], e2[3], u[3];
  detail::tiltBasis(tilt, e1, e2, u);
  T w[3];
  for (int i = 0; i < 3; ++i) {
    w[i] = T(base_R_tool(i, 0)) * y[0] + T(base_R_tool(i, 1)) * y[1] + T(base_R_tool(i, 2)) * y[2] +
           vperp[0] * e1[i] + vperp[1] * e2[i] + along[0] * u[i];
  }
  T turned[3];
  detail::turnAboutAxis(tilt, scale, seen_rad, w, turned);
  for (int i = 0; i < 3; ++i) out[i] = a[0] * e1[i] + a[1] * e2[i] + turned[i];
  if (reach) {
    T offset[3];
    detail::tcpOffset(tilt, a, scale, reach_rad, offset);
    for (int i = 0; i < 3; ++i) out[i] -= offset[i];
  }
}

}  // namespace

Eigen::Vector3d TurningSensor::locate(const Eigen::Vector3d& sensor_mm, double seen_c_deg,
                                      std::optional<double> reach_c_deg) const {
  const Eigen::Vector3d w = base_R_tool * (tool_R_sensor * sensor_mm + tool_t_sensor_mm);
  Eigen::Vector3d out = axis.carriedAt(w, seen_c_deg);
  if (reach_c_deg) out -= axis.tcpOffsetAt(*reach_c_deg);
  return out;
}

Eigen::Matrix3d TurningSensor::locateCovariance(const Eigen::Vector3d& sensor_mm, double seen_c_deg,
                                                std::optional<double> reach_c_deg) const {
  // The parameters back from the fields: the axis's (axisJets), v = B t - a along its basis.
  using Jet = ceres::Jet<double, 11>;
  const Jet theta[3] = {Jet(0.0, 0), Jet(0.0, 1), Jet(0.0, 2)};
  Jet tj[2], aj[2], sj;
  detail::axisJets(axis, 3, tj, aj, &sj);
  const Eigen::Vector2d tv = detail::tiltOf(axis.direction_base);
  const double tilt[2] = {tv.x(), tv.y()};
  double e1[3], e2[3], u[3];
  detail::tiltBasis(tilt, e1, e2, u);
  const Eigen::Vector3d v = base_R_tool * tool_t_sensor_mm + axis.offset_mm;
  const Jet vj[2] = {Jet(v.dot(Eigen::Map<const Eigen::Vector3d>(e1)), 8),
                     Jet(v.dot(Eigen::Map<const Eigen::Vector3d>(e2)), 9)};
  const Jet lj(v.dot(Eigen::Map<const Eigen::Vector3d>(u)), 10);
  Jet out[3];
  locateModel(base_R_tool, tool_R_sensor * sensor_mm, radFromDeg(seen_c_deg), radFromDeg(reach_c_deg.value_or(0.0)),
              reach_c_deg.has_value(), theta, tj, aj, &sj, vj, &lj, out);
  Eigen::Matrix<double, 3, 11> jacobian;
  for (int i = 0; i < 3; ++i) jacobian.row(i) = out[i].v.transpose();
  return jacobian * covariance * jacobian.transpose();
}

TurningSensor SensorAfterCResult::turningSensor() const {
  TurningSensor t;
  t.base_R_tool = base_R_tool;
  t.tool_R_sensor = rotation;
  t.tool_t_sensor_mm = translation_mm;
  t.axis = axis;
  t.covariance = joint_covariance;
  return t;
}

namespace {

using detail::num;
using detail::TouchCost;
using detail::tcpOffset;
using detail::tiltBasis;
using detail::turnAboutAxis;

/// The angle in (-pi, pi].
double wrap(double rad) { return std::remainder(rad, 2.0 * kPi); }

/// The parameters of (1) and (2) (the header's step 3) but the markers' and the robot's.
struct Params {
  double omega[3] = {0, 0, 0};  ///< R = exp(omega) R0, tool frame
  double tilt[2] = {0, 0};
  double a[2] = {0, 0};
  double scale = 1.0;
  double vperp[2] = {0, 0};  ///< v_perp along e1, e2
  double lambda = 0.0;       ///< v along u
};

/// (1)'s residual, whitened: (p_k + d_k + a + Rot_k (B exp(omega) R0 x + v) - q_m) / sigma.
struct ObservationCost {
  Eigen::Vector3d robot;
  Eigen::Vector3d r0x;  ///< R0 sensor_p
  Eigen::Matrix3d base_R_tool;
  double theta_rad;
  double inv_sigma;
  template <typename T>
  bool operator()(const T* omega, const T* tilt, const T* scale, const T* vperp, const T* lambda, const T* a,
                  const T* q, const T* d, T* residual) const {
    const T y0[3] = {T(r0x(0)), T(r0x(1)), T(r0x(2))};
    T y[3];
    ceres::AngleAxisRotatePoint(omega, y0, y);
    T e1[3], e2[3], u[3];
    tiltBasis(tilt, e1, e2, u);
    T inside[3];
    for (int i = 0; i < 3; ++i) {
      inside[i] = T(base_R_tool(i, 0)) * y[0] + T(base_R_tool(i, 1)) * y[1] + T(base_R_tool(i, 2)) * y[2] +
                  vperp[0] * e1[i] + vperp[1] * e2[i] + lambda[0] * u[i];
    }
    T turned[3];
    turnAboutAxis(tilt, scale, theta_rad, inside, turned);
    for (int i = 0; i < 3; ++i) {
      const T a_i = a[0] * e1[i] + a[1] * e2[i];
      residual[i] = (T(robot(i)) + d[i] + a_i + turned[i] - q[i]) * T(inv_sigma);
    }
    return true;
  }
};

/// The prior on a capture's recording error d_k.
struct RobotPriorCost {
  double inv_sigma;
  template <typename T>
  bool operator()(const T* d, T* residual) const {
    for (int i = 0; i < 3; ++i) residual[i] = d[i] * T(inv_sigma);
    return true;
  }
};

/// t = B^T (v + a) from the parameters (tilt, a, vperp, lambda), templated for the covariance.
template <typename T>
void translationOf(const Eigen::Matrix3d& base_R_tool, const T* tilt, const T* a, const T* vperp, const T* lambda,
                   T* t) {
  T e1[3], e2[3], u[3];
  tiltBasis(tilt, e1, e2, u);
  T base[3];
  for (int i = 0; i < 3; ++i) base[i] = (vperp[0] + a[0]) * e1[i] + (vperp[1] + a[1]) * e2[i] + lambda[0] * u[i];
  for (int i = 0; i < 3; ++i) {
    t[i] = T(base_R_tool(0, i)) * base[0] + T(base_R_tool(1, i)) * base[1] + T(base_R_tool(2, i)) * base[2];
  }
}

Eigen::Matrix3d skew(const Eigen::Vector3d& w) {
  Eigen::Matrix3d s;
  s << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return s;
}

/// SO(3)'s left Jacobian: exp(w + dw) = exp(J_l(w) dw) exp(w) to first order.
Eigen::Matrix3d leftJacobian(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  const Eigen::Matrix3d k = skew(w);
  if (angle < 1e-8) return Eigen::Matrix3d::Identity() + 0.5 * k;
  return Eigen::Matrix3d::Identity() + (1.0 - std::cos(angle)) / (angle * angle) * k +
         (angle - std::sin(angle)) / (angle * angle * angle) * k * k;
}

Eigen::Matrix3d rotationOf(const double* omega, const Eigen::Matrix3d& r0) {
  const Eigen::Vector3d w(omega[0], omega[1], omega[2]);
  if (w.norm() < 1e-15) return r0;
  return Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() * r0;
}

/// Rot(u, phi) as a matrix.
Eigen::Matrix3d turn(const Eigen::Vector3d& u, double phi) { return Eigen::AngleAxisd(phi, u).toRotationMatrix(); }

/// The solve's working state.
struct State {
  State(const SensorAfterCProblem& p, const SensorAfterCOptions& o, SensorAfterCResult& r)
      : problem(p), options(o), result(r), he(p.hand_eye) {}
  const SensorAfterCProblem& problem;
  const SensorAfterCOptions& options;
  SensorAfterCResult& result;
  const HandEyeProblem& he;
  // Step 1
  std::vector<int> group_of;  ///< per capture: its angle's index into result.angles
  // Step 2
  Eigen::Matrix3d r0 = Eigen::Matrix3d::Identity();  ///< tool_R_sensor's start
  Params params;
  std::map<int, std::size_t> slot;  ///< marker id -> index into q
  std::vector<Eigen::Vector3d> q;
  std::vector<Eigen::Vector3d> d;  ///< per capture
  std::vector<int> seen;           ///< per slot: observations
  std::vector<char> contact_usable;
  // Step 3
  double sensor_sigma = 0.0;
  double touch_sigma = 0.0;
  int left_out = -1;  ///< step 4's deletion test: the capture the fit leaves out
  int left_out_contact = -1;  ///< and the contact
  std::vector<TouchedMarker> adjusted_checks;  ///< step 5: the checks where the TCP stood
  double robot_sigma = 0.0;  ///< the robot's recording noise the fit uses (the prior, or measured)
  // Step 1b: a shear with depth the moves at one C angle fit, not refused there (its moves agree
  // within their floors, or too few captures to tell it from one robot position off).
  std::optional<detail::DepthShearFinding> shear;
  int shear_angle = -1;
};

bool fail(State& s, Status status, AfterCReason reason, std::string message, Concerns concerns = {}) {
  s.result.status = status;
  s.result.reason = reason;
  s.result.message = std::move(message);
  s.result.concerns = std::move(concerns);
  return false;
}

/// Step 1: the values and the C angles.
bool checkInput(State& s) {
  const HandEyeProblem& he = s.he;
  const Naming& naming = s.options.naming;
  if (s.problem.capture_c_deg.size() != he.robot_mm.size() || s.problem.contact_c_deg.size() != he.contacts.size() ||
      s.problem.check_c_deg.size() != he.checks.size()) {
    return fail(s, Status::invalid_input, AfterCReason::invalid_input,
                "every capture, contact and check needs its C angle (the sizes do not match)");
  }
  for (std::size_t k = 0; k < he.robot_mm.size(); ++k) {
    if (!he.robot_mm[k].allFinite() || !std::isfinite(s.problem.capture_c_deg[k])) {
      return fail(s, Status::invalid_input, AfterCReason::invalid_input,
                  naming.ofCapture(static_cast<int>(k)) + " has a robot position or C angle that is not a number",
                  Concerns{{static_cast<int>(k)}, {}, {}, {}, -1});
    }
  }
  if (he.observations.empty()) {
    return fail(s, Status::insufficient_data, AfterCReason::invalid_input, "no marker is seen in any capture");
  }
  std::vector<char> has_markers(he.robot_mm.size(), 0);
  std::set<std::pair<int, int>> pairs;
  for (std::size_t i = 0; i < he.observations.size(); ++i) {
    const MarkerObservation& o = he.observations[i];
    if (o.capture < 0 || o.capture >= static_cast<int>(he.robot_mm.size())) {
      return fail(s, Status::invalid_input, AfterCReason::invalid_input,
                  "observation " + std::to_string(i) + " names capture " + std::to_string(o.capture) + ", which does "
                  "not exist", Concerns{{}, {}, {}, {}, static_cast<int>(i)});
    }
    if (!o.sensor_mm.allFinite() || !(o.weight > 0.0) || !std::isfinite(o.weight)) {
      return fail(s, Status::invalid_input, AfterCReason::invalid_input,
                  naming.ofMarker(o.marker) + " in " + naming.ofCapture(o.capture) +
                      " has a position or weight that is not a number (or a weight not above 0)",
                  Concerns{{o.capture}, {o.marker}, {}, {}, static_cast<int>(i)});
    }
    if (!pairs.emplace(o.capture, o.marker).second) {
      return fail(s, Status::invalid_input, AfterCReason::invalid_input,
                  naming.ofMarker(o.marker) + " is observed twice in " + naming.ofCapture(o.capture),
                  Concerns{{o.capture}, {o.marker}, {}, {}, static_cast<int>(i)});
    }
    has_markers[static_cast<std::size_t>(o.capture)] = 1;
  }
  for (std::size_t c = 0; c < he.contacts.size(); ++c) {
    if (!he.contacts[c].base_mm.allFinite() || !std::isfinite(s.problem.contact_c_deg[c])) {
      return fail(s, Status::invalid_input, AfterCReason::invalid_input,
                  naming.ofContact(static_cast<int>(c)) + " has a position or C angle that is not a number",
                  Concerns{{}, {}, {static_cast<int>(c)}, {}, -1});
    }
  }
  for (std::size_t c = 0; c < he.checks.size(); ++c) {
    if (!he.checks[c].base_mm.allFinite() || !std::isfinite(s.problem.check_c_deg[c])) {
      return fail(s, Status::invalid_input, AfterCReason::invalid_input,
                  naming.ofCheck(static_cast<int>(c)) + " has a position or C angle that is not a number",
                  Concerns{{}, {}, {}, {static_cast<int>(c)}, -1});
    }
  }
  const NoiseModel& noise = s.options.noise;
  if (!(noise.sensor_sigma_mm > 0.0) || !(noise.contact_sigma_mm > 0.0) || !(noise.robot_sigma_mm >= 0.0)) {
    return fail(s, Status::invalid_input, AfterCReason::invalid_input,
                "the sensor's and the touches' noise must be above 0 mm");
  }
  // The captures by C angle.
  std::vector<std::pair<double, int>> by_angle;
  for (std::size_t k = 0; k < he.robot_mm.size(); ++k) {
    if (has_markers[k]) by_angle.emplace_back(s.problem.capture_c_deg[k], static_cast<int>(k));
  }
  std::sort(by_angle.begin(), by_angle.end());
  s.group_of.assign(he.robot_mm.size(), -1);
  std::vector<AngleRow>& angles = s.result.angles;
  for (const auto& [deg, k] : by_angle) {
    if (angles.empty() || deg - angles.back().c_deg > s.options.same_angle_deg) {
      angles.emplace_back();
      angles.back().c_deg = deg;
    }
    angles.back().captures.push_back(k);
    s.group_of[static_cast<std::size_t>(k)] = static_cast<int>(angles.size()) - 1;
  }
  double span = 0.0, turn = 0.0;
  for (std::size_t i = 0; i < angles.size(); ++i) {
    for (std::size_t j = i + 1; j < angles.size(); ++j) {
      const double d = std::abs(wrap(radFromDeg(angles[j].c_deg - angles[i].c_deg))) * kDegPerRad;
      span = std::max(span, d);
      turn = std::max(turn, std::min(d, 180.0 - d));  // from the same and from the opposite direction
    }
  }
  s.result.span_deg = span;
  s.result.turn_deg = turn;
  const double min_turn = s.options.min_turn_deg;
  if (static_cast<int>(angles.size()) < s.options.min_angles || turn < min_turn) {
    const std::string plural = angles.size() == 1 ? "" : "s";
    const bool few = static_cast<int>(angles.size()) < s.options.min_angles;
    const std::string how =
        few ? std::string()
            : span >= min_turn ? " whose turns are all within " + num(turn, 1) + " deg of a whole or a half turn"
                               : " at most " + num(span, 1) + " deg apart";
    return fail(s, Status::insufficient_data, AfterCReason::too_few_angles,
                "the captures with markers are at " + std::to_string(angles.size()) + " distinct C angle" + plural +
                    how + ": with the sensor turning with C, capture the board at " +
                    std::to_string(s.options.min_angles) + " or more C angles, two of them " + num(min_turn, 0) +
                    " to " + num(180.0 - min_turn, 0) + " deg apart (a half turn alone cannot tell which way C "
                    "counts; turns of " + num(s.options.advised_turn_deg, 0) + " deg or more determine the axis "
                    "better), keeping the board in view");
  }
  return true;
}

/// The observations of the captures of angle `g` (State::group_of).
std::vector<char> observationsAt(const State& s, int g) {
  std::vector<char> use(s.he.observations.size(), 0);
  for (std::size_t i = 0; i < use.size(); ++i) {
    use[i] = s.group_of[static_cast<std::size_t>(s.he.observations[i].capture)] == g ? 1 : 0;
  }
  return use;
}

/// Step 1b: the moves at each C angle whose captures span 3 directions show a mirrored robot
/// frame themselves (move_consistency.h's first hypothesis: they agree only once one robot axis
/// is negated), before the turns are read (a mirror makes them look about an axis off Z, or
/// counted the other way); moves that disagree while no one capture (nor two swapped) explains
/// it, and that a shear with depth fits at the robot's usual noise, are a sensor whose points
/// shear (depth_shear.h; step 4 would name the capture moved farthest along Z). Moves that
/// disagree otherwise are left to step 4, which names the capture.
bool movesAtEachAngle(State& s) {
  const ObservationIndex index = indexObservations(s.he);
  const std::vector<AngleRow>& angles = s.result.angles;
  HandEyeProblem flipped = s.he;  // the robot's Z negated: a mirror of every move
  for (Eigen::Vector3d& p : flipped.robot_mm) p.z() = -p.z();
  bool tested_clean = false;  // an angle's moves agreeing, with spare dof, and no shear beyond its noise
  for (std::size_t g = 0; g < angles.size(); ++g) {
    if (!spansThreeDirections(s.he, angles[g].captures)) continue;
    const std::vector<char> use = observationsAt(s, static_cast<int>(g));
    const MoveConsistency moves = checkMoveConsistency(s.he, index, use, s.options.noise, {}, s.options.naming);
    if (moves.mirrored) {
      return fail(s, Status::mirrored_frame, AfterCReason::mirrored_frame,
                  "at C = " + num(angles[g].c_deg, 2) + " deg " + moves.message, Concerns{angles[g].captures, {}, {}, {}, -1});
    }
    // The handedness shown only where the mirror of these moves would have disagreed (a third
    // direction short against the floors fits either way).
    if (moves.checked && moves.ok && !checkMoveConsistency(flipped, index, use, s.options.noise).ok) {
      s.result.handedness_from_moves = true;
    }
    // A shear with depth (depth_shear.h): refused where the moves disagree and it explains them,
    // as the translation-only solve does; else kept for later (a warning, or the cause offered
    // when step 4 names a capture of this angle).
    if (!moves.checked || moves.swapped || moves.off) continue;
    NoiseModel usual = s.options.noise;
    usual.robot_sigma_mm = detail::kUsualRobotMm;
    const std::optional<AxisDiagnostics> axes = estimateGantryAxes(s.he, index, use, usual, 10.0);
    if (moves.ok && axes && axes->fit_dof > 0 && !depthShearNotable(*axes)) tested_clean = true;
    const std::optional<detail::DepthShearFinding> shear = detail::findDepthShear(s.he, index, use, usual);
    if (!shear) continue;
    if (moves.ok || !shear->explains) {
      // The first that explains its moves kept (one that does not only offered beside a capture).
      if (!s.shear || (!s.shear->explains && shear->explains)) {
        s.shear = shear;
        s.shear_angle = static_cast<int>(g);
      }
      continue;
    }
    s.result.depth_shear = shear->axes.depth_shear;
    const std::string& m = moves.message;
    return fail(s, Status::inconsistent_moves, AfterCReason::depth_shear,
                "at C = " + num(angles[g].c_deg, 2) + " deg " + m.substr(0, m.find("; no single capture")) + ": " +
                    detail::depthShearCause(shear->axes, true));
  }
  // Tested only where no angle showed a shear (one kept is warned or named, never verified).
  s.result.depth_shear_tested = tested_clean && !s.shear;
  return true;
}

/// The captures of one angle as a problem of their own (observations renumbered).
HandEyeProblem subProblem(const HandEyeProblem& he, const std::vector<int>& captures) {
  HandEyeProblem sub;
  sub.base_R_tool = he.base_R_tool;
  std::map<int, int> local;
  for (const int k : captures) {
    local.emplace(k, static_cast<int>(sub.robot_mm.size()));
    sub.robot_mm.push_back(he.robot_mm[static_cast<std::size_t>(k)]);
  }
  for (const MarkerObservation& o : he.observations) {
    const auto it = local.find(o.capture);
    if (it == local.end()) continue;
    MarkerObservation copy = o;
    copy.capture = it->second;
    sub.observations.push_back(copy);
  }
  return sub;
}

/// Step 2's sensor pose at each C angle in base, up to the shift every marker shares: the
/// reference angle's from its moves, every other's by a rigid fit to the markers it put.
struct AnglePoses {
  std::size_t ref = 0;                ///< the angle whose moves give the rotation
  std::vector<Eigen::Matrix3d> rot;   ///< per angle: base_R_sensor
  std::vector<Eigen::Vector3d> shift; ///< per angle: its translation less the reference's
  std::vector<char> fitted;           ///< per angle: rot and shift are set
};

/// Step 2, the reference angle: the most captures first, whose moves give a rotation
/// (eye_in_hand/rotation.h); false, with the refusal, when no angle's do.
bool referenceRotation(State& s, AnglePoses& poses) {
  const HandEyeProblem& he = s.he;
  std::vector<AngleRow>& angles = s.result.angles;
  std::vector<std::size_t> order(angles.size());
  for (std::size_t g = 0; g < order.size(); ++g) order[g] = g;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t x, std::size_t y) { return angles[x].captures.size() > angles[y].captures.size(); });
  for (const std::size_t g : order) {
    if (angles[g].captures.size() < 3) break;
    std::vector<Eigen::Vector3d> positions;
    for (const int k : angles[g].captures) positions.push_back(he.robot_mm[static_cast<std::size_t>(k)]);
    if (!(spreadCondition(positions) < 1e3)) continue;  // the moves on one line
    const HandEyeProblem sub = subProblem(he, angles[g].captures);
    RotationFitOptions rotation_options;
    rotation_options.min_scale_mm = 0.1 * s.options.noise.sensor_sigma_mm;
    const std::optional<RotationFit> fit = fitRotation(sub, indexObservations(sub), rotation_options);
    if (!fit) continue;
    poses.ref = g;
    poses.rot[g] = he.base_R_tool * fit->tool_R_sensor;
    poses.fitted[g] = 1;
    return true;
  }
  return fail(s, Status::degenerate_motion, AfterCReason::no_rotation,
              "no C angle has captures moved in two non-parallel directions: at one C angle at least, capture "
              "the board at three or more robot positions spanning two directions (as without a C axis), then "
              "turn C for the other captures");
}

/// Each marker's base position, up to the shift all share, from the angles already posed.
std::map<int, Eigen::Vector3d> markerMeans(const State& s, const AnglePoses& poses) {
  const HandEyeProblem& he = s.he;
  std::map<int, std::pair<Eigen::Vector3d, double>> sums;
  for (const MarkerObservation& o : he.observations) {
    const auto g = static_cast<std::size_t>(s.group_of[static_cast<std::size_t>(o.capture)]);
    if (!poses.fitted[g]) continue;
    auto& [sum, w] = sums[o.marker];
    if (w == 0.0) sum.setZero();
    sum += o.weight * (he.robot_mm[static_cast<std::size_t>(o.capture)] + poses.rot[g] * o.sensor_mm + poses.shift[g]);
    w += o.weight;
  }
  std::map<int, Eigen::Vector3d> means;
  for (const auto& [marker, sw] : sums) means.emplace(marker, sw.first / sw.second);
  return means;
}

/// Step 2, every other angle's sensor pose by a rigid fit to the reference's markers (Umeyama
/// 1991); false, with the refusal, when an angle shares too few of them.
bool poseEachAngle(State& s, AnglePoses& poses) {
  const HandEyeProblem& he = s.he;
  std::vector<AngleRow>& angles = s.result.angles;
  const std::map<int, Eigen::Vector3d> from_ref = markerMeans(s, poses);
  for (std::size_t g = 0; g < angles.size(); ++g) {
    if (g == poses.ref) continue;
    std::vector<Eigen::Vector3d> from, to;
    std::vector<double> weights;
    std::map<int, Eigen::Vector3d> shared;
    for (const MarkerObservation& o : he.observations) {
      if (s.group_of[static_cast<std::size_t>(o.capture)] != static_cast<int>(g)) continue;
      const auto it = from_ref.find(o.marker);
      if (it == from_ref.end()) continue;
      from.push_back(o.sensor_mm);
      to.push_back(it->second - he.robot_mm[static_cast<std::size_t>(o.capture)]);
      weights.push_back(o.weight);
      shared.emplace(o.marker, it->second);
    }
    std::vector<Eigen::Vector3d> points;
    for (const auto& [marker, p] : shared) points.push_back(p);
    if (shared.size() < 3 || !(spreadCondition(points) < 1e3)) {
      Concerns about;
      about.captures = angles[g].captures;
      std::string which;
      for (std::size_t i = 0; i < angles[g].captures.size(); ++i) {
        which += (i ? ", " : "") + s.options.naming.ofCapture(angles[g].captures[i]);
      }
      return fail(s, Status::insufficient_data, AfterCReason::angle_unshared,
                  "the captures at C " + num(angles[g].c_deg, 2) + " deg (" + which + ") see " +
                      std::to_string(shared.size()) +
                      " marker" + (shared.size() == 1 ? "" : "s") + " (or markers on one line) of those seen at C " +
                      num(angles[poses.ref].c_deg, 2) + " deg: keep the board in view when turning C (move the gantry to "
                      "bring it back), so that three or more markers are seen at both",
                  about);
    }
    const RigidFit fit = fitRigidWeighted(from, to, weights);
    poses.rot[g] = fit.R;
    poses.shift[g] = fit.t;
    poses.fitted[g] = 1;
  }
  return true;
}

/// Step 2, the axis: u from the relative turns' rotation vectors, s from their angles against
/// the readings (C counted either way), tool_R_sensor at C = 0; false, with the refusal, when the
/// sensor does not turn or not about an axis near Z.
bool axisFromTurns(State& s, const AnglePoses& poses) {
  std::vector<AngleRow>& angles = s.result.angles;
  const Eigen::Matrix3d& B = s.he.base_R_tool;
  const std::vector<Eigen::Matrix3d>& rot = poses.rot;
  const Eigen::Matrix3d& base_R_sensor_ref = rot[poses.ref];
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::vector<double> seen(angles.size(), 0.0), delta(angles.size(), 0.0);
  for (std::size_t g = 0; g < angles.size(); ++g) {
    if (g == poses.ref) continue;
    const Eigen::AngleAxisd aa(rot[g] * base_R_sensor_ref.transpose());
    Eigen::Vector3d n = aa.axis();
    double phi = aa.angle();
    if (n.z() < 0.0) {
      n = -n;
      phi = -phi;
    }
    sum += std::abs(phi) * n;
    seen[g] = phi;
    delta[g] = radFromDeg(angles[g].c_deg - angles[poses.ref].c_deg);
  }
  // Between every two angles: the turn seen and the readings' (step 1 found two min_turn_deg apart).
  double largest = 0.0;
  for (std::size_t g = 0; g < angles.size(); ++g) {
    for (std::size_t h = g + 1; h < angles.size(); ++h) {
      largest = std::max(largest, Eigen::AngleAxisd(rot[g] * rot[h].transpose()).angle());
    }
  }
  const double largest_reading = radFromDeg(s.result.span_deg);
  if (largest < 0.5 * radFromDeg(s.options.min_turn_deg)) {
    return fail(s, Status::inconsistent_moves, AfterCReason::sensor_not_turning,
                "the sensor does not turn with C: its view turns " + num(largest * kDegPerRad, 2) + " deg at most "
                "while C turns " + num(largest_reading * kDegPerRad, 1) + " deg. It sits before C (on the Z "
                "carriage): declare c_axis: {sensor: before_c} and touch a marker at several C angles instead");
  }
  const Eigen::Vector3d u = sum.normalized();
  if (!u.allFinite() || !(u.z() > std::cos(radFromDeg(30.0)))) {
    return fail(s, Status::inconsistent_moves, AfterCReason::not_about_z,
                "the sensor's turns between the C angles are not about an axis near the gantry's Z (" +
                    (u.allFinite() ? num(std::acos(std::clamp(u.z(), -1.0, 1.0)) * kDegPerRad, 1) + " deg off it"
                                   : std::string("no axis")) +
                    "): check that the sensor is mounted after C (it turns with the tool) and robot_axes");
  }
  double best = std::numeric_limits<double>::infinity(), sign = 1.0;
  for (const double s0 : {1.0, -1.0}) {
    double sq = 0.0;
    for (std::size_t g = 0; g < angles.size(); ++g) sq += std::pow(wrap(seen[g] - s0 * delta[g]), 2);
    if (sq < best) {
      best = sq;
      sign = s0;
    }
  }
  double sdd = 0.0, sdp = 0.0;
  for (std::size_t g = 0; g < angles.size(); ++g) {
    seen[g] = sign * delta[g] + wrap(seen[g] - sign * delta[g]);  // unwrapped about the encoder's turn
    sdd += delta[g] * delta[g];
    sdp += delta[g] * seen[g];
  }
  const double scale = sdd > 0.0 ? sdp / sdd : sign;
  // The seen turns from the first angle (step 6's table).
  for (std::size_t g = 0; g < angles.size(); ++g) angles[g].seen_turn_deg = (seen[g] - seen[0]) * kDegPerRad;
  // tool_R_sensor at C = 0.
  const double theta_ref = radFromDeg(angles[poses.ref].c_deg);
  s.r0 = B.transpose() * turn(u, -scale * theta_ref) * base_R_sensor_ref;
  Params& p = s.params;
  const Eigen::Vector2d tilt = detail::tiltOf(u);
  p.tilt[0] = tilt.x();
  p.tilt[1] = tilt.y();
  p.scale = scale;
  return true;
}

/// Step 2, the translation's start: v_perp from the turns' shifts, a and lambda from the
/// contacts (linear), every marker's base position; the markers and captures of the fit.
void translationStart(State& s, const AnglePoses& poses) {
  const HandEyeProblem& he = s.he;
  const std::vector<AngleRow>& angles = s.result.angles;
  Params& p = s.params;
  const double scale = p.scale;
  const double theta_ref = radFromDeg(angles[poses.ref].c_deg);
  const std::vector<Eigen::Vector3d>& shift = poses.shift;
  double e1[3], e2[3], uu[3];
  tiltBasis(p.tilt, e1, e2, uu);
  const Eigen::Map<const Eigen::Vector3d> b1(e1), b2(e2), axis(uu);
  // v_perp: the turns' shifts, t_g = (Rot_g - Rot_ref) v_perp.
  const Eigen::Matrix3d rot_ref = turn(axis, scale * theta_ref);
  Eigen::MatrixXd design(3 * static_cast<Eigen::Index>(angles.size()), 2);
  Eigen::VectorXd rhs(3 * static_cast<Eigen::Index>(angles.size()));
  for (std::size_t g = 0; g < angles.size(); ++g) {
    const Eigen::Matrix3d m = turn(axis, scale * radFromDeg(angles[g].c_deg)) - rot_ref;
    const auto r = 3 * static_cast<Eigen::Index>(g);
    design.block<3, 1>(r, 0) = m * b1;
    design.block<3, 1>(r, 1) = m * b2;
    rhs.segment<3>(r) = shift[g];
  }
  const Eigen::Vector2d vperp = design.colPivHouseholderQr().solve(rhs);
  p.vperp[0] = vperp.x();
  p.vperp[1] = vperp.y();
  const Eigen::Vector3d v_perp = vperp.x() * b1 + vperp.y() * b2;
  // Every marker's base position up to the common shift w_ref = a + Rot_ref v_perp + lambda u,
  // from every angle; the contacts then give a and lambda: -Rot_phi a - lambda u = q^ + Rot_ref v_perp - p.
  const std::map<int, Eigen::Vector3d> q_hat = markerMeans(s, poses);
  std::vector<Eigen::Matrix3d> rows;
  std::vector<Eigen::Vector3d> rights;
  s.contact_usable.assign(he.contacts.size(), 0);
  for (std::size_t c = 0; c < he.contacts.size(); ++c) {
    const auto it = q_hat.find(he.contacts[c].marker);
    if (it == q_hat.end()) continue;
    s.contact_usable[c] = 1;
    const Eigen::Matrix3d rot_phi = turn(axis, scale * radFromDeg(s.problem.contact_c_deg[c]));
    Eigen::Matrix3d m;
    m.col(0) = -rot_phi * b1;
    m.col(1) = -rot_phi * b2;
    m.col(2) = -axis;
    rows.push_back(m);
    rights.push_back(it->second + rot_ref * v_perp - he.contacts[c].base_mm);
  }
  Eigen::Vector3d w_ref = rot_ref * v_perp;
  if (!rows.empty()) {
    Eigen::MatrixXd big(3 * static_cast<Eigen::Index>(rows.size()), 3);
    Eigen::VectorXd right(3 * static_cast<Eigen::Index>(rows.size()));
    for (std::size_t i = 0; i < rows.size(); ++i) {
      big.block<3, 3>(3 * static_cast<Eigen::Index>(i), 0) = rows[i];
      right.segment<3>(3 * static_cast<Eigen::Index>(i)) = rights[i];
    }
    const Eigen::Vector3d x = big.colPivHouseholderQr().solve(right);
    p.a[0] = x(0);
    p.a[1] = x(1);
    p.lambda = x(2);
    w_ref += x(0) * b1 + x(1) * b2 + x(2) * axis;
  }
  s.result.translation_fixed = !rows.empty();
  // The parameters' start: each marker seen twice, touched or checked; each capture's d_k = 0.
  std::map<int, int> count;
  for (const MarkerObservation& o : he.observations) ++count[o.marker];
  const auto wanted = [&](int marker) {
    if (count[marker] >= 2) return true;
    for (const TouchedMarker& t : he.contacts) {
      if (t.marker == marker) return count[marker] >= 1;
    }
    for (const TouchedMarker& t : he.checks) {
      if (t.marker == marker) return count[marker] >= 1;
    }
    return false;
  };
  for (const auto& [marker, base] : q_hat) {
    if (!wanted(marker)) continue;
    s.slot.emplace(marker, s.q.size());
    s.q.push_back(base + w_ref);
    s.seen.push_back(count[marker]);
  }
  s.d.assign(he.robot_mm.size(), Eigen::Vector3d::Zero());
}

/// Step 2: the start.
bool closedFormStart(State& s) {
  const std::size_t n = s.result.angles.size();
  AnglePoses poses{0, std::vector<Eigen::Matrix3d>(n, Eigen::Matrix3d::Identity()),
                   std::vector<Eigen::Vector3d>(n, Eigen::Vector3d::Zero()), std::vector<char>(n, 0)};
  if (!referenceRotation(s, poses) || !poseEachAngle(s, poses) || !axisFromTurns(s, poses)) return false;
  translationStart(s, poses);
  return true;
}

/// Step 3's fit at the noise levels in `s`; false when Ceres fails. `covariance` also gets the
/// covariance problem ready.
struct Fit {
  std::unique_ptr<ceres::Problem> problem;
  std::vector<ceres::ResidualBlockId> observation_blocks;  ///< per observation (nullptr: not used)
  std::vector<ceres::ResidualBlockId> contact_blocks;      ///< per contact (nullptr: not used)
  std::vector<ceres::ResidualBlockId> prior_blocks;        ///< per capture: d_k's prior (nullptr: none)
  int iterations = 0;
  bool at_limit = false;  ///< the last fit stopped at its iteration limit
};

bool runFit(State& s, Fit& fit, bool quick = false) {
  const HandEyeProblem& he = s.he;
  Params& p = s.params;
  ceres::Problem::Options problem_options;
  fit.problem = std::make_unique<ceres::Problem>(problem_options);
  ceres::Problem& problem = *fit.problem;
  fit.observation_blocks.assign(he.observations.size(), nullptr);
  fit.contact_blocks.assign(he.contacts.size(), nullptr);
  for (std::size_t i = 0; i < he.observations.size(); ++i) {
    const MarkerObservation& o = he.observations[i];
    const auto it = s.slot.find(o.marker);
    if (it == s.slot.end()) continue;
    if (o.capture == s.left_out) continue;
    const auto k = static_cast<std::size_t>(o.capture);
    auto* cost = new ceres::AutoDiffCostFunction<ObservationCost, 3, 3, 2, 1, 2, 1, 2, 3, 3>(
        new ObservationCost{he.robot_mm[k], s.r0 * o.sensor_mm, he.base_R_tool, radFromDeg(s.problem.capture_c_deg[k]),
                            std::sqrt(o.weight) / s.sensor_sigma});
    fit.observation_blocks[i] = problem.AddResidualBlock(cost, nullptr, p.omega, p.tilt, &p.scale, p.vperp, &p.lambda,
                                                         p.a, s.q[it->second].data(), s.d[k].data());
  }
  for (std::size_t c = 0; c < he.contacts.size(); ++c) {
    if (!s.contact_usable[c] || static_cast<int>(c) == s.left_out_contact) continue;
    const auto it = s.slot.find(he.contacts[c].marker);
    if (it == s.slot.end()) continue;
    auto* cost = new ceres::AutoDiffCostFunction<TouchCost, 3, 2, 2, 1, 3>(
        new TouchCost{he.contacts[c].base_mm, radFromDeg(s.problem.contact_c_deg[c]), 1.0 / s.touch_sigma});
    fit.contact_blocks[c] = problem.AddResidualBlock(cost, nullptr, p.tilt, p.a, &p.scale, s.q[it->second].data());
  }
  const double robot_sigma = s.robot_sigma;
  fit.prior_blocks.assign(s.d.size(), nullptr);
  for (std::size_t k = 0; k < s.d.size(); ++k) {
    double* d = s.d[k].data();
    if (!problem.HasParameterBlock(d)) continue;
    if (robot_sigma > 0.0) {
      fit.prior_blocks[k] = problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<RobotPriorCost, 3, 3>(new RobotPriorCost{1.0 / robot_sigma}), nullptr, d);
    } else {
      problem.SetParameterBlockConstant(d);
    }
  }
  if (!s.result.translation_fixed) {  // the gauge of the header's (1): lambda and a not measured
    problem.SetParameterBlockConstant(&p.lambda);
    problem.SetParameterBlockConstant(p.a);
  }
  ceres::Solver::Options solver_options;
  // The markers' and the captures' blocks make the problem sparse; dense where no sparse library is.
  solver_options.linear_solver_type =
      ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) ? ceres::SPARSE_SCHUR : ceres::DENSE_SCHUR;
  // quick: the deletion test's refits, from the whole fit's solution (a capture's offset needs no
  // more than 1e-9 of the cost).
  solver_options.max_num_iterations = quick ? 20 : s.options.max_iterations;
  solver_options.function_tolerance = quick ? 1e-9 : 1e-14;
  solver_options.gradient_tolerance = quick ? 1e-10 : 1e-14;
  solver_options.parameter_tolerance = quick ? 1e-9 : 1e-13;
  solver_options.logging_type = ceres::SILENT;
  solver_options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  fit.iterations += static_cast<int>(summary.iterations.size());
  fit.at_limit = summary.termination_type == ceres::NO_CONVERGENCE;
  return summary.IsSolutionUsable();
}

/// The whitened residual of one block, or zero.
Eigen::Vector3d blockResidual(ceres::Problem& problem, ceres::ResidualBlockId id) {
  Eigen::Vector3d r = Eigen::Vector3d::Zero();
  if (id == nullptr) return r;
  double cost = 0.0;
  problem.EvaluateResidualBlock(id, false, &cost, r.data(), nullptr);
  return r;
}

/// The observations' whitened chi-square, per capture and in all, and its dof.
struct ObservationChi {
  std::vector<double> per_capture;  ///< its markers' and its d_k's prior
  std::vector<double> markers;      ///< its markers' alone
  std::vector<int> count;  ///< observations used per capture
  std::vector<int> rows;   ///< residual rows per capture (3 per observation, 3 for its prior)
  double total = 0.0;
  int dof = 0;
};

ObservationChi observationChi(State& s, Fit& fit) {
  const HandEyeProblem& he = s.he;
  ObservationChi chi;
  chi.per_capture.assign(he.robot_mm.size(), 0.0);
  chi.count.assign(he.robot_mm.size(), 0);
  chi.markers.assign(he.robot_mm.size(), 0.0);
  chi.rows.assign(he.robot_mm.size(), 0);
  int used = 0;
  for (std::size_t i = 0; i < he.observations.size(); ++i) {
    if (fit.observation_blocks[i] == nullptr) continue;
    const double sq = blockResidual(*fit.problem, fit.observation_blocks[i]).squaredNorm();
    const auto k = static_cast<std::size_t>(he.observations[i].capture);
    chi.per_capture[k] += sq;
    chi.markers[k] += sq;
    ++chi.count[k];
    chi.rows[k] += 3;
    chi.total += sq;
    ++used;
  }
  // A recording error d_k shows in its prior more than in the markers (they follow it).
  for (std::size_t k = 0; k < fit.prior_blocks.size(); ++k) {
    if (fit.prior_blocks[k] == nullptr) continue;
    const double sq = blockResidual(*fit.problem, fit.prior_blocks[k]).squaredNorm();
    chi.per_capture[k] += sq;
    chi.rows[k] += 3;
    chi.total += sq;
  }
  // 3 per observation, less each marker's 3 and the rotation's, axis's and v_perp's 8 (each
  // prior's 3 rows pay for its d_k's 3 unknowns).
  chi.dof = std::max(0, 3 * used - 3 * static_cast<int>(s.q.size()) - 8);
  return chi;
}

/// One capture against the others' fit (s.left_out): the weighted mean of its markers'
/// residuals with d_k = 0 (where the others put it less where its robot says, mm) and their
/// spread about that mean (reduced chi-square at the sensor's noise).
struct LeftOut {
  bool tested = false;
  Eigen::Vector3d mean_mm = Eigen::Vector3d::Zero();
  double mean_statistic = 0.0;   ///< |mean|^2 / (sigma_r^2 + sigma_s^2 / sum w): chi-square(3)
  double shape_statistic = 0.0;  ///< spread / sigma_s^2 / (3 N - 3): about 1
  int observations = 0;
  double weight_sum = 0.0;  ///< of its observations' weights
};

/// The whole fit's parameters, put back when it goes: a refit without one capture or contact
/// leaves the whole fit as it was.
class KeepParameters {
 public:
  explicit KeepParameters(State& s) : s_(s), params_(s.params), q_(s.q), d_(s.d) {}
  ~KeepParameters() {
    s_.params = params_;
    s_.q = q_;
    s_.d = d_;
  }
  KeepParameters(const KeepParameters&) = delete;
  KeepParameters& operator=(const KeepParameters&) = delete;

 private:
  State& s_;
  const Params params_;
  const std::vector<Eigen::Vector3d> q_, d_;
};

LeftOut leftOutCapture(State& s, std::size_t k) {
  LeftOut out;
  const HandEyeProblem& he = s.he;
  const KeepParameters keep(s);
  s.left_out = static_cast<int>(k);
  Fit fit;
  const bool solved = runFit(s, fit, true);
  s.left_out = -1;
  if (solved) {
    std::vector<Eigen::Vector3d> e;
    std::vector<double> w;
    const Params& p = s.params;
    const double zero[3] = {0, 0, 0};
    for (const MarkerObservation& o : he.observations) {
      if (o.capture != static_cast<int>(k)) continue;
      const auto it = s.slot.find(o.marker);
      // A marker no other capture sees is placed by a touch alone (or not at all): not a test of k.
      if (it == s.slot.end() || s.seen[it->second] < 2 || !fit.problem->HasParameterBlock(s.q[it->second].data())) {
        continue;
      }
      const ObservationCost cost{he.robot_mm[k], s.r0 * o.sensor_mm, he.base_R_tool,
                                 radFromDeg(s.problem.capture_c_deg[k]), 1.0};
      Eigen::Vector3d r;
      cost(p.omega, p.tilt, &p.scale, p.vperp, &p.lambda, p.a, s.q[it->second].data(), zero, r.data());
      e.push_back(r);
      w.push_back(o.weight);
    }
    if (e.size() >= 3) {
      double sw = 0.0;
      for (std::size_t i = 0; i < e.size(); ++i) {
        out.mean_mm += w[i] * e[i];
        sw += w[i];
      }
      out.mean_mm /= sw;
      double spread = 0.0;
      for (std::size_t i = 0; i < e.size(); ++i) spread += w[i] * (e[i] - out.mean_mm).squaredNorm();
      const double sr = s.robot_sigma, ss = s.sensor_sigma;
      out.mean_statistic = out.mean_mm.squaredNorm() / (sr * sr + ss * ss / sw);
      out.shape_statistic = spread / (ss * ss) / (3.0 * static_cast<double>(e.size()) - 3.0);
      out.observations = static_cast<int>(e.size());
      out.weight_sum = sw;
      out.tested = true;
    }
  }
  return out;
}

/// The median of `v` (0 when empty).
double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

/// Step 4's deletion test (Cook 1977, as tool_axis.h's): each capture left out, the others
/// refitted, and what it saw against where they put it. Its markers' mean offset tests its robot
/// position (chi-square(3)), their spread about it its C angle and its markers (F(3N - 3, inf)),
/// each at the probability shared by the captures and against the other captures' median (the
/// fit's own uncertainty and a noise a little off the prior move every capture alike; a capture
/// off moves one). False, with the refusal naming the capture, when one stands out.
bool deletionTest(State& s, std::vector<LeftOut>& rows) {
  const std::size_t n = s.he.robot_mm.size();
  rows.assign(n, LeftOut{});
  for (std::size_t k = 0; k < n; ++k) rows[k] = leftOutCapture(s, k);
  const double p_shared = std::pow(s.options.gate_probability, 1.0 / static_cast<double>(n));
  int worst = -1;
  double worst_excess = 1.0;
  bool worst_is_mean = false;
  for (std::size_t k = 0; k < n; ++k) {
    if (!rows[k].tested) continue;
    std::vector<double> mean_others, shape_others;
    for (std::size_t j = 0; j < n; ++j) {
      if (j == k || !rows[j].tested) continue;
      mean_others.push_back(rows[j].mean_statistic);
      shape_others.push_back(rows[j].shape_statistic);
    }
    if (mean_others.size() < 2) continue;
    const double chi3_median = 2.3660;  // the median of chi-square(3)
    const double mean_gate = chiSquareQuantile(p_shared, 3) * std::max(1.0, median(mean_others) / chi3_median);
    // The spread's gate also at capture_outlier_factor squared: a capture predicted from fewer
    // others at its angle carries more of the fit's own uncertainty into its spread than the
    // median shows; a wrong angle or marker is far beyond (3 deg at 100 mm: 5 mm).
    const double factor = s.options.capture_outlier_factor;
    const double shape_gate =
        std::max(fQuantile(p_shared, 3 * rows[k].observations - 3, 100000) * std::max(1.0, median(shape_others)),
                 factor * factor);
    const double mean_excess = rows[k].mean_statistic / mean_gate, shape_excess = rows[k].shape_statistic / shape_gate;
    if (std::max(mean_excess, shape_excess) > worst_excess) {
      worst_excess = std::max(mean_excess, shape_excess);
      worst = static_cast<int>(k);
      worst_is_mean = mean_excess >= shape_excess;
    }
  }
  if (worst < 0) return true;
  const auto k = static_cast<std::size_t>(worst);
  const Naming& naming = s.options.naming;
  const std::string what =
      worst_is_mean ? "the other captures put its markers " + num(rows[k].mean_mm.norm(), 3) +
                          " mm from where its robot position says (direction " +
                          detail::vec(rows[k].mean_mm.normalized(), 2) +
                          "): its robot position is off its record, or the board moved"
                    : "its markers do not fit where the other captures put them by any shift (" +
                          num(std::sqrt(rows[k].shape_statistic), 1) + " times the sensor's noise): its C angle is "
                          "not the one it was captured at, or markers are misidentified";
  return fail(s, Status::inconsistent_moves, AfterCReason::capture_disagrees,
              naming.ofCapture(worst) + " (C " + num(s.problem.capture_c_deg[k], 2) + " deg, " +
                  naming.ofRobotPosition(s.he.robot_mm[k]) + ") disagrees with the others: " + what +
                  ". Check its C angle and its robot position (the ones it was captured at, not the next stop's), "
                  "or leave it out",
              Concerns{{worst}, {}, {}, {}, -1});
}

/// Step 4's contact that stands out: each left out, the others refitted (quick), its residual of
/// (2) against their own scatter (never below the prior): F(3, 3 (K - 1) - 3) at the gate's
/// probability shared by the contacts (as tool_axis.h's step 5).
struct StandingOut {
  int contact = -1;
  double statistic = 0.0;  ///< its mean square over the others' reduced chi-square
  double offset_mm = 0.0;  ///< |its residual|, mm
};

std::optional<StandingOut> contactStandingOut(State& s, int contacts) {
  const int rest_dof = 3 * (contacts - 1) - 3;
  if (rest_dof < 1) return std::nullopt;
  const HandEyeProblem& he = s.he;
  const double p_shared = std::pow(s.options.gate_probability, 1.0 / static_cast<double>(contacts));
  std::optional<StandingOut> best;
  double best_excess = 1.0;
  for (std::size_t c = 0; c < he.contacts.size(); ++c) {
    if (!s.contact_usable[c]) continue;
    const auto it = s.slot.find(he.contacts[c].marker);
    if (it == s.slot.end()) continue;
    const KeepParameters keep(s);
    s.left_out_contact = static_cast<int>(c);
    Fit fit;
    const bool solved = runFit(s, fit, true);
    s.left_out_contact = -1;
    if (solved) {
      const TouchCost cost{he.contacts[c].base_mm, radFromDeg(s.problem.contact_c_deg[c]), 1.0 / s.touch_sigma};
      Eigen::Vector3d r;
      cost(s.params.tilt, s.params.a, &s.params.scale, s.q[it->second].data(), r.data());
      double rest = 0.0;
      for (const ceres::ResidualBlockId id : fit.contact_blocks) rest += blockResidual(*fit.problem, id).squaredNorm();
      const double statistic = (r.squaredNorm() / 3.0) / std::max(1.0, rest / rest_dof);
      const double excess = statistic / fQuantile(p_shared, 3, rest_dof);
      if (excess > best_excess) {
        best_excess = excess;
        best = StandingOut{static_cast<int>(c), statistic, r.norm() * s.touch_sigma};
      }
    }
  }
  return best;
}

/// Step 3's sensor noise measured from the whole fit's residuals, step 4's quick look at the
/// captures, and the fit repeated at the measured noise; false, with the refusal.
bool sensorNoiseAndQuickLook(State& s, Fit& fit) {
  SensorAfterCResult& result = s.result;
  const NoiseModel& noise = s.options.noise;
  const Naming& naming = s.options.naming;
  // The sensor's noise from the residuals (noise.h).
  const ObservationChi chi = observationChi(s, fit);
  const double measured = chi.dof > 0 ? s.sensor_sigma * std::sqrt(chi.total / chi.dof) : 0.0;
  result.noise.sensor = noiseLevel(noise.sensor_sigma_mm, measured, chi.dof, kFewNoiseDof);
  result.noise.robot = noiseLevel(noise.robot_sigma_mm, 0.0, 0, 1);
  // Step 4, the captures: the worst one's reduced chi-square against the others' (F test; the
  // probability shared by the captures), and far beyond them (3x their RMS: a wrong angle or
  // position is far beyond a sensor noisier at some stops).
  const std::size_t n = s.he.robot_mm.size();
  int worst = -1;
  double worst_ratio = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    if (chi.count[k] == 0) continue;
    const double own = chi.per_capture[k] / chi.rows[k];
    const double rest_dof = chi.dof - chi.rows[k];
    if (rest_dof < 3.0) continue;
    const double rest = (chi.total - chi.per_capture[k]) / rest_dof;
    const double ratio = own / std::max(rest, 1e-12);
    if (ratio > worst_ratio) {
      worst_ratio = ratio;
      worst = static_cast<int>(k);
    }
  }
  result.worst_capture = worst;
  if (worst >= 0) {
    const auto k = static_cast<std::size_t>(worst);
    const int d1 = chi.rows[k];
    const int d2 = chi.dof - d1;
    const double p_shared = std::pow(s.options.gate_probability, 1.0 / static_cast<double>(n));
    const double factor = s.options.capture_outlier_factor;
    if (worst_ratio > factor * factor && worst_ratio > fQuantile(p_shared, d1, d2)) {
      double rest_markers = 0.0;
      int rest_count = 0;
      for (std::size_t j = 0; j < n; ++j) {
        if (j == k) continue;
        rest_markers += chi.markers[j];
        rest_count += chi.count[j];
      }
      const double own_rms = s.sensor_sigma * std::sqrt(chi.markers[k] / chi.count[k]);
      const double rest_rms = s.sensor_sigma * std::sqrt(rest_markers / std::max(1, rest_count));
      return fail(s, Status::inconsistent_moves, AfterCReason::capture_disagrees,
                  naming.ofCapture(worst) + " (C " + num(s.problem.capture_c_deg[k], 2) + " deg, " +
                      naming.ofRobotPosition(s.he.robot_mm[k]) + ") disagrees with the others: its markers lie " +
                      num(own_rms, 3) + " mm (RMS) from where the other captures put them (theirs " + num(rest_rms, 3) +
                      " mm), and its robot position would have to be " + num(s.d[k].norm(), 3) + " mm off its "
                      "record. Check its C angle and its robot position (the ones it was captured at, not the next "
                      "stop's), or leave it out",
                  Concerns{{worst}, {}, {}, {}, -1});
    }
  }
  if (result.noise.sensor.used_mm > s.sensor_sigma * (1.0 + 1e-6)) {
    s.sensor_sigma = result.noise.sensor.used_mm;
    if (!runFit(s, fit)) {
      return fail(s, Status::insufficient_data, AfterCReason::no_solution,
                  "the fit of the sensor's pose and the C axis failed at the sensor's measured noise");
    }
  }
  return true;
}

/// Step 4's deletion test, and the robot's noise from the same offsets (the fit repeated at it
/// when the data reject the prior); false, with the refusal.
bool deletionAndRobotNoise(State& s, Fit& fit) {
  SensorAfterCResult& result = s.result;
  const NoiseModel& noise = s.options.noise;
  std::vector<LeftOut> left_out;
  if (!deletionTest(s, left_out)) return false;
  // The robot's noise from the same: each capture's offset where the others put it is its
  // recording error, its markers' noise over N and the others' fit's own error (not taken off:
  // the measurement errs high), E |mean|^2 = 3 (sigma_r^2 + sigma_s^2 / N) + ...
  if (noise.robot_sigma_mm > 0.0) {
    double sum = 0.0;
    int tested = 0;
    for (const LeftOut& row : left_out) {
      if (!row.tested) continue;
      sum += row.mean_mm.squaredNorm() / 3.0 - s.sensor_sigma * s.sensor_sigma / row.weight_sum;
      ++tested;
    }
    const int dof = 3 * tested - 3;
    const double robot_measured = tested >= 2 ? std::sqrt(std::max(0.0, sum / tested)) : 0.0;
    result.noise.robot = noiseLevel(noise.robot_sigma_mm, robot_measured, std::max(0, dof), kFewNoiseDof);
    if (result.noise.robot.used_mm > s.robot_sigma * (1.0 + 1e-6)) {
      s.robot_sigma = result.noise.robot.used_mm;
      s.touch_sigma = std::hypot(noise.contact_sigma_mm, s.robot_sigma);
      if (!runFit(s, fit)) {
        return fail(s, Status::insufficient_data, AfterCReason::no_solution,
                    "the fit of the sensor's pose and the C axis failed at the robot's measured noise");
      }
    }
  }
  return true;
}

/// Step 4's contacts: their chi-square, the one standing out, or their scatter taken as noise
/// (the fit repeated at it); the contact noise level; false, with the refusal.
bool testContacts(State& s, Fit& fit) {
  SensorAfterCResult& result = s.result;
  const NoiseModel& noise = s.options.noise;
  const Naming& naming = s.options.naming;
  // Step 4, the contacts: their chi-square against 3 (K - 1) dof.
  int contacts = 0, worst_contact = -1;
  double sum_sq = 0.0, worst_sq = -1.0;
  for (std::size_t c = 0; c < s.he.contacts.size(); ++c) {
    if (fit.contact_blocks[c] == nullptr) continue;
    const double sq = blockResidual(*fit.problem, fit.contact_blocks[c]).squaredNorm();
    sum_sq += sq;
    ++contacts;
    if (sq > worst_sq) {
      worst_sq = sq;
      worst_contact = static_cast<int>(c);
    }
  }
  const int touch_dof = 3 * (contacts - 1);
  if (touch_dof > 0) {
    const double reduced = sum_sq / touch_dof;
    const double gate = chiSquareQuantile(s.options.gate_probability, touch_dof);
    const double most = s.options.max_scatter_factor;
    // Beyond the gate: does one contact stand out against the others (deletion, F test)?
    const std::optional<StandingOut> out = sum_sq > gate ? contactStandingOut(s, contacts) : std::nullopt;
    if (out || (sum_sq > gate && !(touch_dof >= 8 && reduced <= most * most))) {
      const int named = out ? out->contact : worst_contact;
      const TouchedMarker& t = s.he.contacts[static_cast<std::size_t>(named)];
      const std::string which = naming.ofContact(named) + " (" + naming.ofMarker(t.marker) + ", C " +
                                num(s.problem.contact_c_deg[static_cast<std::size_t>(named)], 2) + " deg)";
      return fail(s, Status::no_contact_consensus, AfterCReason::contacts_disagree,
                  out ? which + " disagrees with the other contacts: left out, they put its marker " +
                            num(out->offset_mm, 3) + " mm from where it was touched (" +
                            num(std::sqrt(out->statistic), 1) + "x their own scatter). Check its marker index and C "
                            "angle, and touch it again"
                      : "the contacts disagree with one another beyond the touches' noise (" +
                            num(std::sqrt(reduced), 1) + "x it) and no one of them explains it; the worst is " + which +
                            ", " + num(std::sqrt(worst_sq) * s.touch_sigma, 3) + " mm from where the sensor puts its "
                            "marker: check the contacts' marker indices and C angles, and touch them again",
                  Concerns{{}, {t.marker}, {named}, {}, -1});
    }
    if (sum_sq > gate) {
      result.warnings.push_back({WarningKind::contacts_scatter,
                                 "the contacts scatter " + num(std::sqrt(reduced), 2) + " times the touches' noise "
                                 "(none stands out): every touch is taken as that noisy; check the touch "
                                 "repeatability (solve.contact_sigma_mm) or touch them again",
                                 {}});
    }
    if (reduced > 1.0) {  // Birge's ratio: the touches as noisy as they scatter
      result.touch_noise_factor = std::sqrt(reduced);
      s.touch_sigma *= result.touch_noise_factor;
      if (!runFit(s, fit)) {
        return fail(s, Status::insufficient_data, AfterCReason::no_solution,
                    "the fit of the sensor's pose and the C axis failed at the touches' measured noise");
      }
    }
  }
  NoiseLevel& contact = result.noise.contact;
  contact.prior_mm = noise.contact_sigma_mm;
  contact.dof = std::max(0, touch_dof);
  contact.measured_mm = contact.dof > 0 ? noise.contact_sigma_mm * std::sqrt(sum_sq / contact.dof) : 0.0;
  contact.prior_statistic = contact.dof > 0 ? sum_sq : 0.0;
  contact.used_mm = contact.estimate_mm = noise.contact_sigma_mm * result.touch_noise_factor;
  contact.prior_rejected = result.touch_noise_factor > 1.0 && contact.dof > 0 &&
                           sum_sq > chiSquareQuantile(kPriorTestProbability, contact.dof);
  return true;
}

/// Steps 3 and 4: the fit, the sensor's noise measured and the fit again, the captures' and the
/// contacts' tests.
bool fitAndTest(State& s, Fit& fit) {
  SensorAfterCResult& result = s.result;
  const NoiseModel& noise = s.options.noise;
  s.sensor_sigma = noise.sensor_sigma_mm;
  s.robot_sigma = noise.robot_sigma_mm;
  s.touch_sigma = std::hypot(noise.contact_sigma_mm, noise.robot_sigma_mm);
  if (!runFit(s, fit)) {
    return fail(s, Status::insufficient_data, AfterCReason::no_solution,
                "the fit of the sensor's pose and the C axis failed: check each capture's C angle and robot position");
  }
  if (!sensorNoiseAndQuickLook(s, fit) || !deletionAndRobotNoise(s, fit) || !testContacts(s, fit)) return false;
  const ObservationChi chi = observationChi(s, fit);
  result.chi_square = chi.total;
  result.dof = chi.dof;
  result.iterations = fit.iterations;
  return true;
}

/// Step 5's residual tables: per observation, per capture, the markers' positions.
void residualTables(State& s, Fit& fit) {
  SensorAfterCResult& result = s.result;
  const HandEyeProblem& he = s.he;
  ceres::Problem& problem = *fit.problem;
  result.observation_residual_mm.assign(he.observations.size(), Eigen::Vector3d::Zero());
  result.capture_rms_mm.assign(he.robot_mm.size(), 0.0);
  std::vector<int> per(he.robot_mm.size(), 0);
  double sum_sq = 0.0;
  int used = 0;
  for (std::size_t i = 0; i < he.observations.size(); ++i) {
    if (fit.observation_blocks[i] == nullptr) continue;
    const double w = std::sqrt(he.observations[i].weight) / s.sensor_sigma;
    const Eigen::Vector3d r = blockResidual(problem, fit.observation_blocks[i]) / w;
    result.observation_residual_mm[i] = r;
    const auto k = static_cast<std::size_t>(he.observations[i].capture);
    result.capture_rms_mm[k] += r.squaredNorm();
    ++per[k];
    sum_sq += r.squaredNorm();
    ++used;
  }
  for (std::size_t k = 0; k < per.size(); ++k) {
    if (per[k] > 0) result.capture_rms_mm[k] = std::sqrt(result.capture_rms_mm[k] / per[k]);
  }
  result.rms_mm = used > 0 ? std::sqrt(sum_sq / used) : 0.0;
  result.robot_correction_mm = s.d;
  for (const auto& [marker, index] : s.slot) {
    result.markers.push_back(marker);
    result.marker_base_mm.push_back(s.q[index]);
  }
}

/// Step 5's contact rows; the contacts the translation rests on (said when one).
int contactRows(State& s, Fit& fit) {
  SensorAfterCResult& result = s.result;
  const HandEyeProblem& he = s.he;
  ceres::Problem& problem = *fit.problem;
  for (std::size_t ci = 0; ci < he.contacts.size(); ++ci) {
    ContactResult row;
    row.contact = static_cast<int>(ci);
    row.marker = he.contacts[ci].marker;
    const auto it = s.slot.find(row.marker);
    row.captures = it == s.slot.end() ? 0 : s.seen[it->second];
    row.inlier = fit.contact_blocks[ci] != nullptr;
    if (row.inlier) {
      row.residual_mm = -blockResidual(problem, fit.contact_blocks[ci]) * s.touch_sigma;  // predicted - touched
      row.residual_norm_mm = row.residual_mm.norm();
      row.disagreement_mm = row.residual_norm_mm;
      row.disagreement_sigma = row.residual_norm_mm / s.touch_sigma;
      row.predicted_mm = s.q[it->second];
    } else {
      result.warnings.push_back({WarningKind::contact_unseen,
                                 s.options.naming.ofContact(row.contact) + " (" +
                                     s.options.naming.ofMarker(row.marker) +
                                     ") is not seen in any capture and is not used",
                                 Concerns{{}, {row.marker}, {row.contact}, {}, -1}});
    }
    result.contacts.push_back(row);
  }
  int usable = 0;
  for (const ContactResult& row : result.contacts) usable += row.inlier ? 1 : 0;
  result.translation_redundant = usable >= 2;
  if (usable == 1) {
    result.warnings.push_back({WarningKind::single_contact,
                               "the translation along the C axis and the TCP's offset from it rest on one contact: a "
                               "bad touch would not be found; touch two or more markers (at any C angles)",
                               {}});
  }
  return usable;
}

/// Step 5's checks at their own angles: the TCP where it stood against the marker the sensor puts
/// there, the expected error from the joint covariance of that marker and the axis.
void checkRows(State& s, const ceres::Covariance& covariance, const std::map<int, const double*>& check_q,
               int contacts_used) {
  SensorAfterCResult& result = s.result;
  const HandEyeProblem& he = s.he;
  Params& p = s.params;
  std::vector<TouchedMarker> checks = he.checks;
  std::vector<std::optional<CheckPrediction>> predictions(checks.size());
  for (std::size_t ci = 0; ci < checks.size(); ++ci) {
    const double phi = radFromDeg(s.problem.check_c_deg[ci]);
    double offset[3];
    tcpOffset(p.tilt, p.a, &p.scale, phi, offset);
    checks[ci].base_mm += Eigen::Map<Eigen::Vector3d>(offset);
    const auto it = check_q.find(checks[ci].marker);
    if (it == check_q.end()) continue;
    // Cov(q_m - offset(phi)) over (tilt, a, s, q_m).
    std::vector<const double*> four{p.tilt, p.a, &p.scale, it->second};
    Eigen::Matrix<double, 8, 8, Eigen::RowMajor> c8;
    covariance.GetCovarianceMatrix(four, c8.data());
    using Jet5 = ceres::Jet<double, 5>;
    const Jet5 t5[2] = {Jet5(p.tilt[0], 0), Jet5(p.tilt[1], 1)};
    const Jet5 a5[2] = {Jet5(p.a[0], 2), Jet5(p.a[1], 3)};
    const Jet5 s5(p.scale, 4);
    Jet5 out[3];
    tcpOffset(t5, a5, &s5, phi, out);
    Eigen::Matrix<double, 3, 8> j = Eigen::Matrix<double, 3, 8>::Zero();
    for (int i = 0; i < 3; ++i) j.block<1, 5>(i, 0) = -out[i].v.transpose();
    j.block<3, 3>(0, 5) = Eigen::Matrix3d::Identity();
    CheckPrediction prediction;
    prediction.base_mm = Eigen::Map<const Eigen::Vector3d>(it->second);
    // The marker's bias repeats in every capture: invisible in the fit, it moves the prediction.
    // The contacted markers' mean bias moves the translation, and so every check (hand_eye.h's
    // b^2 (1 + 1/K), K the contacts used).
    const double bias = s.options.noise.marker_bias_sigma_mm;
    const double bias_sq = bias * bias * (1.0 + 1.0 / std::max(1, contacts_used));
    prediction.covariance_mm2 =
        j * Eigen::Matrix<double, 8, 8>(c8) * j.transpose() + bias_sq * Eigen::Matrix3d::Identity();
    prediction.captures = s.seen[s.slot.at(checks[ci].marker)];
    predictions[ci] = prediction;
  }
  // evaluateChecks asks for one prediction per check, in order (the angle makes a marker's
  // prediction differ between its checks).
  std::size_t next = 0;
  evaluateChecks(checks, s.options.naming, s.touch_sigma,
                 [&](int) { return next < predictions.size() ? predictions[next++] : std::nullopt; }, result,
                 he.check_covariance_mm2);
  s.adjusted_checks = std::move(checks);
}

/// Step 5: the covariance, the result's fields, the checks.
bool finish(State& s, Fit& fit) {
  SensorAfterCResult& result = s.result;
  const HandEyeProblem& he = s.he;
  Params& p = s.params;
  ceres::Problem& problem = *fit.problem;
  // The check markers' positions join the covariance (their prediction is correlated with the axis).
  std::vector<const double*> main{p.omega, p.tilt, p.a, &p.scale, p.vperp, &p.lambda};
  std::vector<const double*> blocks = main;
  std::map<int, const double*> check_q;
  for (const TouchedMarker& t : he.checks) {
    const auto it = s.slot.find(t.marker);
    if (it == s.slot.end() || !problem.HasParameterBlock(s.q[it->second].data())) continue;
    if (check_q.emplace(t.marker, s.q[it->second].data()).second) blocks.push_back(s.q[it->second].data());
  }
  std::vector<std::pair<const double*, const double*>> pairs;
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    for (std::size_t j = i; j < blocks.size(); ++j) {
      if (i >= main.size() && j > i) continue;  // check markers with each other: not needed
      pairs.emplace_back(blocks[i], blocks[j]);
    }
  }
  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)
                                          ? ceres::SPARSE_QR  // the markers' and captures' blocks are sparse
                                          : ceres::DENSE_SVD;
  ceres::Covariance covariance(covariance_options);
  if (!covariance.Compute(pairs, &problem)) {
    return fail(s, Status::insufficient_data, AfterCReason::no_solution,
                "the sensor's pose and the C axis are not determined by these captures (their covariance is "
                "singular): capture at more C angles, farther apart");
  }
  Eigen::Matrix<double, 11, 11, Eigen::RowMajor> c11;
  covariance.GetCovarianceMatrix(main, c11.data());
  // The transform.
  result.base_R_tool = he.base_R_tool;
  result.rotation = rotationOf(p.omega, s.r0);
  double t[3];
  translationOf(he.base_R_tool, p.tilt, p.a, p.vperp, &p.lambda, t);
  result.translation_mm = Eigen::Vector3d(t[0], t[1], t[2]);
  // (theta, t)'s covariance: theta = J_l(omega) d omega; t by jets over (tilt, a, vperp, lambda).
  using Jet = ceres::Jet<double, 11>;
  const Jet tj[2] = {Jet(p.tilt[0], 3), Jet(p.tilt[1], 4)};
  const Jet aj[2] = {Jet(p.a[0], 5), Jet(p.a[1], 6)};
  const Jet vj[2] = {Jet(p.vperp[0], 8), Jet(p.vperp[1], 9)};
  const Jet lj(p.lambda, 10);
  Jet tjet[3];
  translationOf(he.base_R_tool, tj, aj, vj, &lj, tjet);
  Eigen::Matrix<double, 6, 11> jacobian = Eigen::Matrix<double, 6, 11>::Zero();
  jacobian.topLeftCorner<3, 3>() = leftJacobian(Eigen::Vector3d(p.omega[0], p.omega[1], p.omega[2]));
  for (int i = 0; i < 3; ++i) jacobian.row(3 + i) = tjet[i].v.transpose();
  const Eigen::Matrix<double, 11, 11> c = c11;
  result.uncertainty = uncertaintyOf(jacobian * c * jacobian.transpose());
  // The joint covariance in TurningSensor's parameters: theta for omega, v_perp and lambda as they are.
  Eigen::Matrix<double, 11, 11> to_theta = Eigen::Matrix<double, 11, 11>::Identity();
  to_theta.topLeftCorner<3, 3>() = jacobian.topLeftCorner<3, 3>();
  const Eigen::Matrix<double, 11, 11> joint = to_theta * c * to_theta.transpose();
  result.joint_covariance = 0.5 * (joint + joint.transpose());
  // The axis.
  Eigen::Matrix<double, 5, 5> axis_covariance = c.block<5, 5>(3, 3);
  detail::fillAxis(p.tilt, p.a, p.scale, axis_covariance, result.axis);
  result.axis.status = result.translation_fixed ? ToolAxisStatus::ok : ToolAxisStatus::no_solution;
  if (!result.translation_fixed) {
    result.axis.message = "the TCP's offset from the C axis is not measured: no contact is seen by the sensor";
    result.uncertainty.reset();  // the translation along the axis has none: it is not measured
    result.joint_covariance.setZero();
  }
  result.axis.angles = static_cast<int>(result.angles.size());
  result.axis.span_deg = result.span_deg;
  result.axis.touch_noise_factor = result.touch_noise_factor;
  double e1[3], e2[3], uu[3];
  tiltBasis(p.tilt, e1, e2, uu);
  result.sensor_offset_from_axis_mm =
      p.vperp[0] * Eigen::Map<Eigen::Vector3d>(e1) + p.vperp[1] * Eigen::Map<Eigen::Vector3d>(e2);
  result.sensor_radius_mm = result.sensor_offset_from_axis_mm.norm();
  for (AngleRow& row : result.angles) {
    row.residual_deg = wrap(radFromDeg(row.seen_turn_deg - p.scale * (row.c_deg - result.angles.front().c_deg))) *
                       kDegPerRad;
  }
  residualTables(s, fit);
  const int contacts_used = contactRows(s, fit);
  if (result.translation_fixed) checkRows(s, covariance, check_q, contacts_used);  // else no check can be judged
  return true;
}

/// Step 5b: the TCP on the sensor's side of the board at every capture (handedness.h). The TCP
/// and the sensor turn together: at C = c the sensor's origin is Rot B t from the TCP and its
/// axes Rot B R ((1), (2): robot + a + Rot (B t - a) less robot + (I - Rot) a), so in the
/// sensor's frame the TCP is at -R^T t at every C angle, and checkHeadSide on the captures as
/// they are (tool_T_sensor at C = 0) tests every capture at its own angle. A mirrored robot frame
/// whose moves lie in one plane fits the captures and the touches as well as the truth, with the
/// board between the TCP and the sensor (a Z counted downwards), or the sensor looking up at it
/// (X or Y inverted).
bool headSide(State& s) {
  SensorAfterCResult& result = s.result;
  if (!result.translation_fixed) return true;
  const std::vector<char> all(s.he.observations.size(), 1);
  result.head_side = checkHeadSide(s.he, all, result.rotation, result.translation_mm, {}, s.options.naming);
  if (result.head_side.ok) return true;
  std::string message = result.head_side.message;
  if (result.axis.encoder_scale < 0.0) {
    message += "; the sensor's turns also look counted the other way (encoder scale " +
               num(result.axis.encoder_scale, 3) + "): a mirrored frame reverses them, so fix the axes first";
  }
  result.axis.status = ToolAxisStatus::no_solution;  // fitted in a mirrored frame: not to be used
  result.uncertainty.reset();
  return fail(s, Status::mirrored_frame, AfterCReason::mirrored_frame, message,
              Concerns{{result.head_side.capture}, {}, {}, {}, -1});
}

/// Step 4 named a capture of the angle whose moves fit a shear with depth (step 1b): a sensor
/// whose points shear reads, there, as that capture's robot position off (the capture moved
/// farthest along Z stands out). With spare captures to tell them apart the shear is the cause
/// (depth_shear); with none it is offered beside the capture.
void shearBehindCapture(State& s) {
  SensorAfterCResult& result = s.result;
  if (!s.shear || result.reason != AfterCReason::capture_disagrees) return;
  const std::vector<int>& at = result.angles[static_cast<std::size_t>(s.shear_angle)].captures;
  const bool there = std::any_of(result.concerns.captures.begin(), result.concerns.captures.end(),
                                 [&](int k) { return std::find(at.begin(), at.end(), k) != at.end(); });
  if (!there) return;
  const std::string c = num(result.angles[static_cast<std::size_t>(s.shear_angle)].c_deg, 2);
  if (!s.shear->explains) {
    result.message += "; or, at C = " + c + " deg, " + detail::depthShearCause(s.shear->axes, false);
    return;
  }
  result.depth_shear = s.shear->axes.depth_shear;
  result.reason = AfterCReason::depth_shear;
  result.message = "at C = " + c + " deg the captures moved in 3 directions show that " +
                   detail::depthShearCause(s.shear->axes, true) +
                   "; read as a rigid sensor, one capture stands out instead: " + result.message;
  result.concerns = {};
}

/// Step 6: the encoder's warnings.
void encoderWarnings(State& s) {
  SensorAfterCResult& result = s.result;
  const double scale = result.axis.encoder_scale, sigma = result.axis.encoder_scale_sigma;
  if (scale < 0.0) {
    result.warnings.push_back({WarningKind::c_encoder,
                               "C counts the other way: a positive C turns the sensor clockwise about the axis seen "
                               "from above (encoder scale " + num(scale, 5) + "); the result holds as measured, but "
                               "check which way the controller counts C: the dataset's angles are meant "
                               "counter-clockwise",
                               {}});
  }
  const double off = std::abs(std::abs(scale) - 1.0);
  if (off > 3.0 * sigma && off > 5e-4) {
    result.warnings.push_back({WarningKind::c_encoder,
                               "the C encoder reads " + num(100.0 * std::abs(1.0 / std::abs(scale) - 1.0), 2) + " % " +
                                   (std::abs(scale) < 1.0 ? "more" : "less") + " than the sensor saw C turn (scale " +
                                   num(std::abs(scale), 5) + " +- " + num(sigma, 5) +
                                   "): check the axis's gear ratio or steps per degree in the controller",
                               {}});
  }
  if (result.span_deg < s.options.advised_turn_deg) {
    result.warnings.push_back({WarningKind::c_turn_small,
                               "the C angles are at most " + num(result.span_deg, 1) + " deg apart: turns of " +
                                   num(s.options.advised_turn_deg, 0) + " deg or more determine the axis better (tilt "
                                   "now " + num(result.axis.tilt_sigma_deg, 4) + " deg 1 sigma)",
                               {}});
  }
}

}  // namespace

SensorAfterCResult solveSensorAfterC(const SensorAfterCProblem& problem, const SensorAfterCOptions& options) {
  SensorAfterCResult result;
  State s(problem, options, result);
  if (!checkInput(s) || !movesAtEachAngle(s)) return result;
  if (!closedFormStart(s)) return result;
  Fit fit;
  if (!fitAndTest(s, fit)) {
    shearBehindCapture(s);
    return result;
  }
  if (!finish(s, fit) || !headSide(s)) return result;
  encoderWarnings(s);
  if (result.translation_fixed &&
      !gateCalibrationChecks(s.adjusted_checks, options, s.touch_sigma,
                             "check each capture's C angle, the contacts' marker indices and C angles, and that the "
                             "board did not move",
                             result)) {
    return result;
  }
  if (fit.at_limit) {
    result.warnings.push_back({WarningKind::refinement_limit,
                               "the fit of the sensor's pose and the C axis stopped at its iteration limit (" +
                                   std::to_string(options.max_iterations) + "): the result may not be the best one",
                               {}});
  }
  const std::string few = fewDofWarning(result.noise.sensor, "the sensor's noise",
                                        "capture more markers or more captures");
  if (!few.empty()) result.warnings.push_back({WarningKind::few_noise_dof, few, {}});
  if (!result.translation_fixed) {
    // The translation (its part along the axis, and across it the TCP's offset) is not measured:
    // not given, rather than a 0 that would read as a value.
    const double nan = std::numeric_limits<double>::quiet_NaN();
    result.translation_mm = Eigen::Vector3d::Constant(nan);
    result.axis.offset_mm = Eigen::Vector3d::Constant(nan);
    result.axis.radius_mm = result.axis.radius_sigma_mm = result.axis.offset_sigma_mm = nan;
    result.status = Status::insufficient_data;
    result.reason = AfterCReason::translation_unfixed;
    result.message =
        "no contact is seen by the sensor: the captures give the rotation, the C axis's tilt and the sensor's "
        "position across it (" + num(result.sensor_radius_mm, 2) + " mm from the axis), but the translation along "
        "the axis and the TCP's offset from it come only from a touch, so no translation is given. Touch one "
        "marker the sensor sees (or more) with the TCP and add it as a contact";
    return result;
  }
  if (s.shear && s.shear->explains) {
    // The moves agree within their floors, but fit a shear with depth: the result holds at the
    // board's depth; elsewhere a point is off by the shear per mm of depth.
    result.depth_shear = s.shear->axes.depth_shear;
    result.warnings.push_back(
        {WarningKind::depth_shear,
         "at C = " + num(result.angles[static_cast<std::size_t>(s.shear_angle)].c_deg, 2) +
             " deg the captures moved in 3 directions show that " + detail::depthShearCause(s.shear->axes, true) +
             ". The sensor-after-C solve takes the sensor as rigid: the result holds at the board's depth, a point "
             "at another depth is off by that much per mm of depth; check the sensor's intrinsics (a depth map's cx "
             "and cy) or its own calibration",
         {}});
  }
  if (!result.handedness_from_moves && !result.head_side.decisive) {
    result.warnings.push_back({WarningKind::handedness_unverified,
                               "the moves cannot show a robot axis that counts the other way (a Z counted "
                               "downwards, an inverted axis): they lie in one plane at every C angle, or a move "
                               "along Z is too short to tell from its mirror; and " +
                                   headSideUndecided(result.head_side, options.naming) +
                                   "; the checks on the board's plane cannot show it either: at one C angle add a "
                                   "capture moved along Z (e.g. 40 mm)",
                               {}});
  }
  result.status = Status::ok;
  return result;
}

}  // namespace gantrycal::calib
