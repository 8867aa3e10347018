#include "gantrycal/calib/eye_in_hand/displacement_noise.h"

#include <algorithm>
#include <cmath>

namespace gantrycal::calib {
namespace {

// Fewest degrees of freedom for a measured level to be used (below, the prior alone).
constexpr int kMinSensorDof = 10;
constexpr int kMinRobotDof = 3;

}  // namespace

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
