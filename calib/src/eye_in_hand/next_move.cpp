// The next move to capture: calib/include/gantrycal/calib/eye_in_hand/next_move.h.
#include "gantrycal/calib/eye_in_hand/next_move.h"
#include "gantrycal/calib/angles.h"
#include "gantrycal/calib/eye_in_hand/observation_index.h"
#include "gantrycal/calib/eye_in_hand/refinement.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>

namespace gantrycal::calib {
namespace {

/// The robot positions' principal directions (columns, the largest extent first) and their
/// extents along them, mm.
struct Spread {
  Eigen::Matrix3d directions = Eigen::Matrix3d::Identity();
  Eigen::Vector3d extent = Eigen::Vector3d::Zero();
};

Spread spreadOf(const std::vector<Eigen::Vector3d>& robot) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& r : robot) mean += r;
  mean /= static_cast<double>(robot.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& r : robot) scatter += (r - mean) * (r - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
  Spread spread;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d d = eig.eigenvectors().col(2 - i);
    spread.directions.col(i) = d;
    double lo = INFINITY, hi = -INFINITY;
    for (const auto& r : robot) {
      lo = std::min(lo, d.dot(r));
      hi = std::max(hi, d.dot(r));
    }
    spread.extent(i) = hi - lo;
  }
  return spread;
}

/// A direction of moves shorter than this shows nothing beyond noise, mm.
constexpr double kDirectionMm = 10.0;
/// A shorter move is recommended over the best when it gives this share of the best's gain.
constexpr double kGainShare = 0.95;

/// The rotation's covariance from the displacements of `problem`, rad^2, tool frame; infinite
/// (on the diagonal) when they do not determine it (moves in fewer than two directions: the
/// covariance then holds only what the model's small terms leave of the rotation about the one
/// move).
Eigen::Matrix3d rotationCovariance(const HandEyeProblem& problem, const Eigen::Matrix3d& tool_R_sensor,
                                   const NoiseModel& noise) {
  const Eigen::Matrix3d undetermined = Eigen::Matrix3d::Identity() * std::numeric_limits<double>::infinity();
  if (!(spreadOf(problem.robot_mm).extent(1) >= kDirectionMm)) return undetermined;
  const ObservationIndex index = indexObservations(problem);
  const std::vector<char> use(problem.observations.size(), 1);
  const std::optional<Eigen::Matrix3d> covariance =
      displacementRotationCovariance(problem, index, use, tool_R_sensor, noise);
  if (!covariance || !covariance->allFinite()) return undetermined;
  return *covariance;
}

/// The 1 sigma about the weakest axis of a rotation covariance, deg.
double sigmaDeg(const Eigen::Matrix3d& covariance) {
  if (!covariance.allFinite()) return std::numeric_limits<double>::infinity();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(covariance);
  return std::sqrt(std::max(0.0, eig.eigenvalues()(2))) * kDegPerRad;
}

}  // namespace

double workingPointSigmaMm(const Eigen::Matrix3d& rotation_covariance, const Eigen::Matrix3d& tool_R_sensor,
                           const Eigen::Vector3d& sensor_point_mm) {
  if (!rotation_covariance.allFinite()) return std::numeric_limits<double>::infinity();
  const Eigen::Vector3d q = tool_R_sensor * sensor_point_mm;
  Eigen::Matrix3d cross;
  cross << 0, -q.z(), q.y(), q.z(), 0, -q.x(), -q.y(), q.x(), 0;
  return std::sqrt(std::max(0.0, (cross * rotation_covariance * cross.transpose()).trace()));
}

namespace {

/// The RMS over `points` of workingPointSigmaMm, mm (0 for none).
double pointsSigmaMm(const Eigen::Matrix3d& covariance, const Eigen::Matrix3d& tool_R_sensor,
                     const std::vector<Eigen::Vector3d>& points) {
  if (points.empty()) return 0.0;
  double sum = 0.0;
  for (const auto& p : points) sum += std::pow(workingPointSigmaMm(covariance, tool_R_sensor, p), 2);
  return std::sqrt(sum / static_cast<double>(points.size()));
}

/// The whole calibration's covariance (theta rad, t mm; refinement.h's two-stage estimator) that
/// `problem` would give with contacts on `markers`, each touched where the first capture and
/// eq. (1) put it (t = 0: the covariance does not depend on t); nullopt when the rotation is not
/// determined (as rotationCovariance) or no planned marker is seen in the first capture.
std::optional<Matrix6d> calibrationCovariance(const HandEyeProblem& problem, const Eigen::Matrix3d& tool_R_sensor,
                                              const NoiseModel& noise, const std::vector<int>& markers) {
  if (!(spreadOf(problem.robot_mm).extent(1) >= kDirectionMm)) return std::nullopt;
  HandEyeProblem with = problem;
  with.contacts.clear();
  with.checks.clear();
  with.contact_covariance_mm2.clear();  // the planned contacts are touched at C = 0
  with.check_covariance_mm2.clear();
  for (const int marker : markers) {
    for (const auto& o : problem.observations) {
      if (o.capture == 0 && o.marker == marker) {
        with.contacts.push_back({marker, problem.robot_mm[0] + problem.base_R_tool * (tool_R_sensor * o.sensor_mm)});
        break;
      }
    }
  }
  if (with.contacts.empty()) return std::nullopt;
  const ObservationIndex index = indexObservations(with);
  const std::vector<char> use(with.observations.size(), 1);
  std::vector<int> contacts(with.contacts.size());
  for (std::size_t c = 0; c < contacts.size(); ++c) contacts[c] = static_cast<int>(c);
  RefineOptions refine;
  refine.loss = RobustLoss::none;  // at the prediction every residual is its noise: no outlier
  const RefinementInput input{with, index, use, contacts, tool_R_sensor, Eigen::Vector3d::Zero(), noise, refine};
  const std::optional<Matrix6d> covariance = handEyeCovariance(input);
  if (!covariance || !covariance->allFinite()) return std::nullopt;
  return covariance;
}

/// The RMS over `points` (sensor frame) of the whole calibration's 1-sigma error length at each,
/// sqrt(trace(J C J^T)) with J = [-B [R p]x, B] (hand_eye.cpp's check rows, without the point's
/// own measurement); infinite without a covariance.
double pointsCalibrationSigmaMm(const std::optional<Matrix6d>& covariance, const Eigen::Matrix3d& base_R_tool,
                                const Eigen::Matrix3d& tool_R_sensor, const std::vector<Eigen::Vector3d>& points) {
  if (points.empty()) return 0.0;
  if (!covariance) return std::numeric_limits<double>::infinity();
  double sum = 0.0;
  for (const auto& p : points) {
    const Eigen::Vector3d q = tool_R_sensor * p;
    Eigen::Matrix3d cross;
    cross << 0, -q.z(), q.y(), q.z(), 0, -q.x(), -q.y(), q.x(), 0;
    Eigen::Matrix<double, 3, 6> j;
    j.leftCols<3>() = -base_R_tool * cross;
    j.rightCols<3>() = base_R_tool;
    sum += std::max(0.0, (j * *covariance * j.transpose()).trace());
  }
  return std::sqrt(sum / static_cast<double>(points.size()));
}

/// The recommendation (an index into plan.candidates, -1 for none eligible): `keyOf` ranks a
/// candidate, `now` is that value without one, `normal` the moves' plane's normal and `want_out`
/// whether only moves out of it are eligible.
int recommend(const NextMovePlan& plan, const std::function<double(const MovePrediction&)>& keyOf, double now,
              const Eigen::Vector3d& normal, bool want_out) {
  int recommended = -1;
  // The recommendation: among the candidates that give at least 95 % of the best one's gain (of
  // those out of the moves' plane while two directions are seen but not three: the third is what
  // they still cannot show), the shortest, which keeps more of the board in view. The gain is in
  // the variance (sigma^2 now less sigma^2 after); while the rotation is still open (sigma now
  // infinite), within 1 % of the best. (Looking two captures ahead, each of the 8 best valued by
  // the best it leaves after one more move, chose the same moves in the study of docs/accuracy.md.)
  auto eligible = [&](const MovePrediction& c) {
    return !want_out || (std::abs(c.move_mm.normalized().dot(normal)) >= 0.5 && std::isfinite(c.rotation_sigma_deg));
  };
  std::vector<double> value(plan.candidates.size(), std::numeric_limits<double>::infinity());
  std::vector<std::size_t> shortlist;
  for (std::size_t i = 0; i < plan.candidates.size(); ++i) {
    if (!eligible(plan.candidates[i])) continue;
    shortlist.push_back(i);
    value[i] = keyOf(plan.candidates[i]);
  }
  double best = std::numeric_limits<double>::infinity();
  for (const std::size_t i : shortlist) best = std::min(best, value[i]);
  auto goodEnough = [&](double v) {
    if (v == best) return true;
    if (!std::isfinite(now)) return v <= 1.01 * best;
    return now * now - v * v >= kGainShare * (now * now - best * best);
  };
  for (const std::size_t i : shortlist) {
    const MovePrediction& c = plan.candidates[i];
    if (!goodEnough(value[i])) continue;
    if (recommended < 0 ||
        c.move_mm.norm() < plan.candidates[static_cast<std::size_t>(recommended)].move_mm.norm()) {
      recommended = static_cast<int>(i);
    }
  }
  return recommended;
}

}  // namespace

NextMovePlan planNextMove(const HandEyeProblem& problem, const Eigen::Matrix3d& tool_R_sensor,
                          const NoiseModel& noise, const NextMoveOptions& options) {
  NextMovePlan plan;
  if (problem.robot_mm.empty() || problem.observations.empty()) {
    plan.message = "no capture yet: capture the board first";
    return plan;
  }
  const std::vector<Eigen::Vector3d>& points = options.working_points_sensor_mm;
  plan.rotation_covariance = rotationCovariance(problem, tool_R_sensor, noise);
  plan.rotation_sigma_deg = sigmaDeg(plan.rotation_covariance);
  // The working points' error: the rotation's share, or with the contacts planned the whole
  // calibration's.
  const bool whole = !points.empty() && !options.planned_contact_markers.empty();
  const auto pointsSigma = [&](const HandEyeProblem& p, const Eigen::Matrix3d& rotation_covariance) {
    if (!whole) return pointsSigmaMm(rotation_covariance, tool_R_sensor, points);
    return pointsCalibrationSigmaMm(calibrationCovariance(p, tool_R_sensor, noise, options.planned_contact_markers),
                                    p.base_R_tool, tool_R_sensor, points);
  };
  plan.includes_touches = whole;
  if (whole) {
    plan.touch_floor_mm = std::sqrt(3.0 / static_cast<double>(options.planned_contact_markers.size())) *
                          noise.contact_sigma_mm;
  }
  plan.working_point_sigma_mm = pointsSigma(problem, plan.rotation_covariance);
  // What the plan minimises: the working points' error when there are any (A-optimal over them:
  // a plan that minimised the worst axis alone chased the rotation about the optical axis, which
  // moves the board's points least, and needed more captures; docs/accuracy.md).
  const auto key = [&](double rotation_sigma_deg, double working_point_sigma_mm) {
    return points.empty() ? rotation_sigma_deg : working_point_sigma_mm;
  };
  const Spread spread = spreadOf(problem.robot_mm);
  plan.moves_in_one_plane = problem.robot_mm.size() < 4 || !(spread.extent(2) >= kDirectionMm);
  plan.target_reached =
      options.target_rotation_sigma_deg > 0.0 && plan.rotation_sigma_deg <= options.target_rotation_sigma_deg;

  // The first capture's markers, where a capture moved by m from it would see them.
  const Eigen::Vector3d& origin = problem.robot_mm[0];
  const Eigen::Matrix3d sensor_R_base = (problem.base_R_tool * tool_R_sensor).transpose();
  std::vector<MarkerObservation> first;
  for (const auto& o : problem.observations) {
    if (o.capture == 0) first.push_back(o);
  }
  if (first.empty()) {
    plan.message = "the first capture has no marker: the moves are planned from it";
    return plan;
  }
  const double r = std::sqrt(0.5);
  const std::vector<Eigen::Vector3d> lateral{{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0},
                                             {r, r, 0}, {r, -r, 0}, {-r, r, 0}, {-r, -r, 0}};
  const std::vector<Eigen::Vector3d> vertical{{0, 0, 1}, {0, 0, -1}};
  // `base` with a capture at `robot` added: the first capture's markers, shifted as eq. (1) moves them.
  auto withCapture = [&](const HandEyeProblem& base, const Eigen::Vector3d& robot) {
    HandEyeProblem with = base;
    with.robot_mm.push_back(robot);
    const int capture = static_cast<int>(base.robot_mm.size());
    const Eigen::Vector3d shift = sensor_R_base * (robot - origin);
    for (const auto& o : first) with.observations.push_back({capture, o.marker, o.sensor_mm - shift, o.weight});
    return with;
  };
  auto standsAt = [](const HandEyeProblem& p, const Eigen::Vector3d& robot) {
    for (const auto& existing : p.robot_mm) {
      if ((existing - robot).norm() < 0.5 * kDirectionMm) return true;
    }
    return false;
  };
  auto consider = [&](const Eigen::Vector3d& direction, double length) {
    if (!(length > 0.0)) return;
    const Eigen::Vector3d move = direction * length;
    const Eigen::Vector3d robot = origin + move;
    if (standsAt(problem, robot)) return;  // a capture stands there
    if (options.feasible && !options.feasible(move)) return;
    const HandEyeProblem with = withCapture(problem, robot);
    const Eigen::Matrix3d covariance = rotationCovariance(with, tool_R_sensor, noise);
    plan.candidates.push_back({move, robot, sigmaDeg(covariance), covariance, pointsSigma(with, covariance)});
  };
  for (const auto& d : lateral) {
    for (const double l : options.lateral_mm) consider(d, l);
  }
  for (const auto& d : vertical) {
    for (const double l : options.vertical_mm) consider(d, l);
  }
  if (plan.candidates.empty()) {
    plan.message = "no candidate move: give lengths to try (NextMoveOptions), or every one leaves what is feasible";
    return plan;
  }
  const auto keyOf = [&key](const MovePrediction& c) { return key(c.rotation_sigma_deg, c.working_point_sigma_mm); };
  std::sort(plan.candidates.begin(), plan.candidates.end(), [&keyOf](const MovePrediction& a, const MovePrediction& b) {
    if (keyOf(a) != keyOf(b)) return keyOf(a) < keyOf(b);
    return a.move_mm.norm() < b.move_mm.norm();
  });
  const bool want_out = plan.moves_in_one_plane && std::isfinite(plan.rotation_sigma_deg);
  plan.recommended = recommend(plan, keyOf, key(plan.rotation_sigma_deg, plan.working_point_sigma_mm),
                               spread.directions.col(2), want_out);
  if (plan.recommended < 0) plan.recommended = 0;  // no candidate out of the plane was asked for
  plan.ok = true;
  return plan;
}

}  // namespace gantrycal::calib
