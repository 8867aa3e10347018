#include "gantrycal/calib/noise.h"

#include "gantrycal/calib/check_gate.h"

#include "text.h"

#include <algorithm>
#include <cmath>

namespace gantrycal::calib {
namespace {

// Fewest degrees of freedom for a measured level to be used (below, the prior alone).
constexpr int kMinSensorDof = 10;
constexpr int kMinRobotDof = 3;

}  // namespace

NoiseLevel noiseLevel(double prior_mm, double measured_mm, int dof, int min_dof) {
  NoiseLevel l;
  l.prior_mm = prior_mm;
  l.dof = dof;
  l.measured_mm = dof > 0 ? measured_mm : 0.0;
  if (dof < min_dof || dof <= 0) {
    l.used_mm = l.estimate_mm = prior_mm;
    return l;
  }
  l.estimate_mm = std::max(prior_mm, measured_mm);
  // One-sided test of H0 "sigma = prior": nu s^2 / prior^2 ~ chi-square(nu) under H0 (noise.h).
  const double statistic = prior_mm > 0.0 ? dof * measured_mm * measured_mm / (prior_mm * prior_mm) : INFINITY;
  l.prior_statistic = statistic;
  l.prior_rejected = dof > 2 && statistic > chiSquareQuantile(kPriorTestProbability, dof);
  // Rejected: s with Student's allowance, E[t(nu)^2] = nu / (nu - 2); otherwise as before.
  l.used_mm = l.prior_rejected ? measured_mm * std::sqrt(dof / (dof - 2.0)) : l.estimate_mm;
  return l;
}

std::string fewDofWarning(const NoiseLevel& level, const std::string& what, const std::string& fix) {
  if (!level.prior_rejected || level.dof >= kFewNoiseDof ||
      !(level.prior_statistic > chiSquareQuantile(kPriorWarnProbability, level.dof))) {
    return {};
  }
  // sigma / s lies below sqrt(nu / q_0.05(nu)) with 95 %; the level used already carries
  // sqrt(nu / (nu - 2)) of it, so the stated 1 sigma may still be small by the ratio.
  const double small = std::sqrt((level.dof - 2.0) / chiSquareQuantile(1.0 - kPriorTestProbability, level.dof));
  using detail::num;
  return what + " was measured from only " + std::to_string(level.dof) + " degrees of freedom and is above its prior (" +
         num(level.measured_mm) + " vs " + num(level.prior_mm) + " mm): the stated 1 sigma uses " +
         num(level.used_mm) + " mm (Student's allowance for so few) and may still be up to about " + num(small, 1) +
         "x small; " + fix;
}


NoiseReport measureDisplacementNoise(const HandEyeProblem& problem, const ObservationIndex& index,
                                     const Eigen::Matrix3d& tool_R_sensor,
                                     const std::vector<char>& use, const NoiseModel& prior) {
  const auto& obs = problem.observations;
  const int n = static_cast<int>(obs.size());
  const int captures = index.captures;
  std::vector<Eigen::Vector3d> residual(n, Eigen::Vector3d::Zero());
  std::vector<char> in_fit(n, 0);
  std::vector<Eigen::Vector3d> capture_sum(captures, Eigen::Vector3d::Zero());
  std::vector<int> capture_count(captures, 0);
  int observations = 0, tracks = 0;

  for (const MarkerTrack& track : index.tracks) {
    double w_sum = 0.0;
    int count = 0;
    Eigen::Vector3d y_mean = Eigen::Vector3d::Zero();
    for (int i = track.begin; i < track.end; ++i) {
      const int o = index.order[i];
      if (!use[o]) continue;
      const double w = obs[o].weight;
      w_sum += w;
      ++count;
      y_mean += w * (problem.base_R_tool * (tool_R_sensor * obs[o].sensor_mm) +
                     problem.robot_mm[obs[o].capture]);
    }
    if (count < 2) continue;
    y_mean /= w_sum;
    ++tracks;
    for (int i = track.begin; i < track.end; ++i) {
      const int o = index.order[i];
      if (!use[o]) continue;
      // Scaled to weight 1, so that the level is that of a weight-1 observation.
      residual[o] = std::sqrt(obs[o].weight) *
                    (problem.base_R_tool * (tool_R_sensor * obs[o].sensor_mm) +
                     problem.robot_mm[obs[o].capture] - y_mean);
      in_fit[o] = 1;
      capture_sum[obs[o].capture] += residual[o];
      ++capture_count[obs[o].capture];
      ++observations;
    }
  }

  int captures_used = 0;
  double inv_markers = 0.0;  // mean of 1 / M_k
  for (int k = 0; k < captures; ++k) {
    if (capture_count[k] == 0) continue;
    ++captures_used;
    capture_sum[k] /= capture_count[k];  // now the capture's mean residual e_k
    inv_markers += 1.0 / capture_count[k];
  }
  if (captures_used > 0) inv_markers /= captures_used;

  double within = 0.0;
  for (int o = 0; o < n; ++o) {
    if (in_fit[o]) within += (residual[o] - capture_sum[obs[o].capture]).squaredNorm();
  }
  double between = 0.0;
  for (int k = 0; k < captures; ++k) {
    if (capture_count[k] > 0) between += capture_sum[k].squaredNorm();
  }

  // Degrees of freedom per axis of the double-centred residuals, times three axes.
  const int sensor_dof = std::max(0, 3 * (observations - tracks - captures_used + 1));
  const int robot_dof = std::max(0, 3 * (captures_used - 1) - 3);
  const double sensor = sensor_dof > 0 ? std::sqrt(within / sensor_dof) : 0.0;
  const double robot =
      robot_dof > 0
          ? std::sqrt(std::max(0.0, between / robot_dof - sensor * sensor * inv_markers))
          : 0.0;

  NoiseReport report;
  report.sensor = noiseLevel(prior.sensor_sigma_mm, sensor, sensor_dof, kMinSensorDof);
  report.robot = noiseLevel(prior.robot_sigma_mm, robot, robot_dof, kMinRobotDof);
  report.contact = noiseLevel(prior.contact_sigma_mm, 0.0, 0, 1);
  return report;
}

}  // namespace gantrycal::calib
