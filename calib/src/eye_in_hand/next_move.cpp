// The next move to capture: calib/include/gantrycal/calib/eye_in_hand/next_move.h.
#include "gantrycal/calib/eye_in_hand/next_move.h"
#include "gantrycal/calib/angles.h"
#include "gantrycal/calib/eye_in_hand/observation_index.h"
#include "gantrycal/calib/eye_in_hand/refinement.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>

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

/// The rotation's 1 sigma about its weakest axis, deg, from the displacements of `problem`;
/// infinite when they do not determine it (moves in fewer than two directions: the covariance
/// then holds only what the model's small terms leave of the rotation about the one move).
double rotationSigmaDeg(const HandEyeProblem& problem, const Eigen::Matrix3d& tool_R_sensor, const NoiseModel& noise) {
  if (!(spreadOf(problem.robot_mm).extent(1) >= kDirectionMm)) return std::numeric_limits<double>::infinity();
  const ObservationIndex index = indexObservations(problem);
  const std::vector<char> use(problem.observations.size(), 1);
  const std::optional<Eigen::Matrix3d> covariance =
      displacementRotationCovariance(problem, index, use, tool_R_sensor, noise);
  if (!covariance) return std::numeric_limits<double>::infinity();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(*covariance);
  const double largest = eig.eigenvalues()(2);
  if (!std::isfinite(largest)) return std::numeric_limits<double>::infinity();
  return std::sqrt(std::max(0.0, largest)) * kDegPerRad;
}

}  // namespace

NextMovePlan planNextMove(const HandEyeProblem& problem, const Eigen::Matrix3d& tool_R_sensor,
                          const NoiseModel& noise, const NextMoveOptions& options) {
  NextMovePlan plan;
  if (problem.robot_mm.empty() || problem.observations.empty()) {
    plan.message = "no capture yet: capture the board first";
    return plan;
  }
  plan.rotation_sigma_deg = rotationSigmaDeg(problem, tool_R_sensor, noise);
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
  auto consider = [&](const Eigen::Vector3d& direction, double length) {
    if (!(length > 0.0)) return;
    const Eigen::Vector3d move = direction * length;
    const Eigen::Vector3d robot = origin + move;
    for (const auto& existing : problem.robot_mm) {
      if ((existing - robot).norm() < 0.5 * kDirectionMm) return;  // a capture stands there
    }
    HandEyeProblem with = problem;
    with.robot_mm.push_back(robot);
    const int capture = static_cast<int>(problem.robot_mm.size());
    const Eigen::Vector3d shift = sensor_R_base * move;
    for (const auto& o : first) with.observations.push_back({capture, o.marker, o.sensor_mm - shift, o.weight});
    plan.candidates.push_back({move, robot, rotationSigmaDeg(with, tool_R_sensor, noise)});
  };
  for (const auto& d : lateral) {
    for (const double l : options.lateral_mm) consider(d, l);
  }
  for (const auto& d : vertical) {
    for (const double l : options.vertical_mm) consider(d, l);
  }
  if (plan.candidates.empty()) {
    plan.message = "no candidate move: give lengths to try (NextMoveOptions)";
    return plan;
  }
  std::sort(plan.candidates.begin(), plan.candidates.end(), [](const MovePrediction& a, const MovePrediction& b) {
    if (a.rotation_sigma_deg != b.rotation_sigma_deg) return a.rotation_sigma_deg < b.rotation_sigma_deg;
    return a.move_mm.norm() < b.move_mm.norm();
  });
  // The recommendation: among the candidates within 1 % of the best sigma (of those out of the
  // moves' plane while two directions are seen but not three: the third is what they still cannot
  // show), the shortest, which keeps more of the board in view.
  const bool want_out = plan.moves_in_one_plane && std::isfinite(plan.rotation_sigma_deg);
  const Eigen::Vector3d normal = spread.directions.col(2);  // the plane's normal
  auto eligible = [&](const MovePrediction& c) {
    return !want_out || (std::abs(c.move_mm.normalized().dot(normal)) >= 0.5 && std::isfinite(c.rotation_sigma_deg));
  };
  double best = std::numeric_limits<double>::infinity();
  for (const auto& c : plan.candidates) {
    if (eligible(c)) best = std::min(best, c.rotation_sigma_deg);
  }
  for (std::size_t i = 0; i < plan.candidates.size(); ++i) {
    const MovePrediction& c = plan.candidates[i];
    if (!eligible(c)) continue;
    if (!(c.rotation_sigma_deg <= 1.01 * best || c.rotation_sigma_deg == best)) continue;
    if (plan.recommended < 0 ||
        c.move_mm.norm() < plan.candidates[static_cast<std::size_t>(plan.recommended)].move_mm.norm()) {
      plan.recommended = static_cast<int>(i);
    }
  }
  if (plan.recommended < 0) plan.recommended = 0;  // no candidate out of the plane was asked for
  plan.ok = true;
  return plan;
}

}  // namespace gantrycal::calib
