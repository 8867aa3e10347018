// The side of the board the head is on (handedness.h).
#include "gantrycal/calib/eye_in_hand/handedness.h"

#include "common/text.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace gantrycal::calib {

using detail::num;

namespace {

/// The plane of capture k's markers in the sensor frame: centroid and unit normal towards the
/// sensor's origin; false with fewer than 3 markers or markers on (or within 2 mm RMS of) one line.
bool capturePlane(const HandEyeProblem& problem, const std::vector<char>& use, int k, Eigen::Vector3d* centroid,
                  Eigen::Vector3d* normal) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (std::size_t o = 0; o < problem.observations.size(); ++o) {
    if (!use[o] || problem.observations[o].capture != k) continue;
    sum += problem.observations[o].sensor_mm;
    ++n;
  }
  if (n < 3) return false;
  const Eigen::Vector3d c = sum / n;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (std::size_t o = 0; o < problem.observations.size(); ++o) {
    if (!use[o] || problem.observations[o].capture != k) continue;
    const Eigen::Vector3d d = problem.observations[o].sensor_mm - c;
    scatter += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
  // On one line, or nearly: the markers' width across it (RMS) must stand well above a sensor's
  // noise for their plane's normal to mean anything (a row of markers a fraction of a mm wide
  // would tilt it arbitrarily).
  constexpr double kMinWidthMm = 2.0;
  if (!(eig.eigenvalues()(1) > 1e-6 * eig.eigenvalues()(2)) || !(eig.eigenvalues()(1) > n * kMinWidthMm * kMinWidthMm)) {
    return false;
  }
  Eigen::Vector3d nrm = eig.eigenvectors().col(0);
  if (nrm.dot(-c) < 0.0) nrm = -nrm;
  *centroid = c;
  *normal = nrm;
  return true;
}

}  // namespace

HeadSide checkHeadSide(const HandEyeProblem& problem, const std::vector<char>& use,
                       const Eigen::Matrix3d& tool_R_sensor, const Eigen::Vector3d& tool_t_sensor_mm,
                       const HeadSideOptions& options, const Naming& naming) {
  HeadSide side;
  if (!tool_R_sensor.allFinite() || !tool_t_sensor_mm.allFinite()) return side;
  const Eigen::Vector3d view = problem.base_R_tool * tool_R_sensor * Eigen::Vector3d::UnitZ();
  side.sensor_looks_up = view.z() > 0.5;
  side.sensor_looks_down = view.z() < -0.5;
  const Eigen::Vector3d tcp_in_sensor = -tool_R_sensor.transpose() * tool_t_sensor_mm;
  double worst = INFINITY, farthest = -INFINITY;
  for (int k = 0; k < static_cast<int>(problem.robot_mm.size()); ++k) {
    Eigen::Vector3d c, n;
    if (!capturePlane(problem, use, k, &c, &n)) continue;
    side.checked = true;
    const double d_sensor = n.dot(-c);
    const double d_tcp = n.dot(tcp_in_sensor - c);
    const double margin = std::max(options.margin_mm, options.margin_relative * d_sensor);
    if (d_tcp + margin < worst) {
      worst = d_tcp + margin;
      side.capture = k;
      side.tcp_mm = d_tcp;
      side.sensor_mm = d_sensor;
    }
    if (d_tcp - margin > farthest) {
      farthest = d_tcp - margin;
      side.near_capture = k;
      side.near_tcp_mm = d_tcp;
      side.near_margin_mm = margin;
    }
  }
  // A mirror flips every capture's d_tcp: refused at any capture whose TCP is truly beyond the margin.
  side.decisive = side.checked && worst >= 0.0 && farthest > 0.0;
  if (!side.checked || worst >= 0.0) return side;
  side.ok = false;
  std::string cause, key;
  if (side.sensor_looks_down) {
    // Moves in one plane fit the right rotation whatever Z's sign; the touches then put the board
    // above the head.
    cause = "the robot's Z axis counts downwards (the robot positions and the touches then put the board above the "
            "head)";
    key = "'robot_axes: [x, y, -z]'";
  } else if (side.sensor_looks_up) {
    cause = "the robot's X or Y axis counts the other way (the moves then turn the sensor to look up at the board "
            "from below)";
    key = "'robot_axes: [x, -y, z]' (or [-x, y, z])";
  } else {
    cause = "one robot axis counts the other way";
    key = "'robot_axes: [x, y, -z]' for a Z that counts downwards";
  }
  side.message = "at " + naming.ofCapture(side.capture) + " the calibration puts the TCP " + num(-side.tcp_mm, 1) +
                 " mm behind the board (on the side away from the sensor, which is " + num(side.sensor_mm, 1) +
                 " mm in front of it), where the head cannot be: the robot's frame is mirrored against the sensor's "
                 "camera frame -- " +
                 cause + ". Declare how the controller counts its axes in dataset.yaml, e.g. " + key +
                 " (the robot positions and touches stay as the controller gave them); if the robot positions and "
                 "the touches were recorded in different frames (a user or work frame), record both in one";
  return side;
}

std::string headSideUndecided(const HeadSide& side, const Naming& naming) {
  if (side.decisive) return {};
  if (!side.checked) return "no capture sees 3 markers off one line to check the head's side of the board";
  return "the TCP is within the margin of the board's plane at every capture (at most " +
         num(std::abs(side.near_tcp_mm), 1) + " mm " + (side.near_tcp_mm >= 0.0 ? "in front of" : "behind") +
         " it, at " + naming.ofCapture(side.near_capture) + ", where the head's side allows " +
         num(side.near_margin_mm, 1) + " mm), where a mirrored frame would put it as far on the other side: the "
         "TCP's side cannot show it either";
}

Eigen::Vector3d robotSpread(const HandEyeProblem& problem, const std::vector<int>& captures) {
  if (captures.empty()) return Eigen::Vector3d::Zero();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const int k : captures) mean += problem.robot_mm[k];
  mean /= static_cast<double>(captures.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const int k : captures) cov += (problem.robot_mm[k] - mean) * (problem.robot_mm[k] - mean).transpose();
  return Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvalues();
}

bool spansThreeDirections(const HandEyeProblem& problem, const std::vector<int>& captures) {
  if (captures.size() < 4) return false;
  const Eigen::Vector3d ev = robotSpread(problem, captures);
  return ev(2) > 0.0 && ev(0) > 1e-3 * ev(2);
}

std::vector<int> observedCaptures(const HandEyeProblem& problem) {
  std::vector<char> seen(problem.robot_mm.size(), 0);
  for (const MarkerObservation& o : problem.observations) {
    if (o.capture >= 0 && o.capture < static_cast<int>(seen.size())) seen[static_cast<std::size_t>(o.capture)] = 1;
  }
  std::vector<int> captures;
  for (std::size_t k = 0; k < seen.size(); ++k) {
    if (seen[k]) captures.push_back(static_cast<int>(k));
  }
  return captures;
}

}  // namespace gantrycal::calib
