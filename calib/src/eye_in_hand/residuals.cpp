#include "gantrycal/calib/eye_in_hand/residuals.h"

#include "eye_in_hand/model.h"

#include <cmath>

namespace gantrycal::calib {

DisplacementResiduals displacementResiduals(const HandEyeProblem& problem,
                                            const ObservationIndex& index,
                                            const Eigen::Matrix3d& tool_R_sensor,
                                            const std::vector<char>& use) {
  const auto& obs = problem.observations;
  const int n = index.captures;
  const Eigen::Matrix3d base_R_sensor = problem.base_R_tool * tool_R_sensor;
  struct Accumulator {
    int count = 0;
    double sum_sq = 0.0, max = 0.0;
    int max_marker = 0;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  };
  std::vector<Accumulator> pair(static_cast<std::size_t>(n) * n);
  DisplacementResiduals result;
  double total_sq = 0.0;
  int total = 0;
  for (const MarkerTrack& track : index.tracks) {
    MarkerResidual marker;
    marker.marker = track.marker;
    double marker_sq = 0.0;
    detail::forEachUsedPair(track, index, use, [&](int a, int b) {
      const int ca = obs[a].capture, cb = obs[b].capture;
      // (2): base_R_tool R (p_b - p_a) + (robot_b - robot_a)
      const Eigen::Vector3d e = base_R_sensor * (obs[b].sensor_mm - obs[a].sensor_mm) +
                                problem.robot_mm[cb] - problem.robot_mm[ca];
      const double norm = e.norm();
      Accumulator& acc = pair[static_cast<std::size_t>(ca) * n + cb];
      ++acc.count;
      acc.sum_sq += norm * norm;
      acc.sum += e;
      if (norm >= acc.max) {
        acc.max = norm;
        acc.max_marker = track.marker;
      }
      ++marker.pairs;
      marker_sq += norm * norm;
      marker.max_mm = std::max(marker.max_mm, norm);
      total_sq += norm * norm;
      ++total;
      result.max_mm = std::max(result.max_mm, norm);
    });
    if (marker.pairs > 0) {
      marker.rms_mm = std::sqrt(marker_sq / marker.pairs);
      result.markers.push_back(marker);
    }
  }
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      const Accumulator& acc = pair[static_cast<std::size_t>(a) * n + b];
      if (acc.count == 0) continue;
      PairResidual p;
      p.capture_a = a;
      p.capture_b = b;
      p.markers = acc.count;
      p.robot_move_mm = (problem.robot_mm[b] - problem.robot_mm[a]).norm();
      p.rms_mm = std::sqrt(acc.sum_sq / acc.count);
      p.max_mm = acc.max;
      p.max_marker = acc.max_marker;
      p.mean_mm = acc.sum / acc.count;
      result.pairs.push_back(p);
    }
  }
  result.rms_mm = total > 0 ? std::sqrt(total_sq / total) : 0.0;
  return result;
}

BasePrediction predictBasePosition(const HandEyeProblem& problem, const ObservationIndex& index,
                                   int marker, const Eigen::Matrix3d& tool_R_sensor,
                                   const Eigen::Vector3d& tool_t_sensor_mm,
                                   const std::vector<char>& use) {
  BasePrediction prediction;
  const MarkerTrack* track = index.find(marker);
  if (track == nullptr) return prediction;
  const auto& obs = problem.observations;
  double w_sum = 0.0, w_sq = 0.0;
  for (int i = track->begin; i < track->end; ++i) {
    const int o = index.order[i];
    if (!use[o]) continue;
    const double w = obs[o].weight;
    // (1): base_p = robot_k + base_R_tool (R sensor_p + t)
    prediction.base_mm += w * (problem.robot_mm[obs[o].capture] +
                               problem.base_R_tool * (tool_R_sensor * obs[o].sensor_mm + tool_t_sensor_mm));
    prediction.sensor_mean_mm += w * obs[o].sensor_mm;
    w_sum += w;
    w_sq += w * w;
    ++prediction.captures;
  }
  if (prediction.captures == 0) return prediction;
  prediction.base_mm /= w_sum;
  prediction.sensor_mean_mm /= w_sum;
  prediction.weight_sum = w_sum;
  prediction.robot_weight_sq = w_sq / (w_sum * w_sum);
  return prediction;
}

}  // namespace gantrycal::calib
