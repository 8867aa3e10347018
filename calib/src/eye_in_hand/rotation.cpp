#include "gantrycal/calib/eye_in_hand/rotation.h"

#include "common/procrustes.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace gantrycal::calib {
namespace {

// Median of the 3D norm of a vector with N(0, I) components: sqrt of chi-square(3)'s median.
constexpr double kChi3Median = 1.5381722;

double rotationAngle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = std::clamp(((a * b.transpose()).trace() - 1.0) / 2.0, -1.0, 1.0);
  // acos is ill-conditioned near 0; use the skew part there.
  const Eigen::Matrix3d d = a * b.transpose();
  const double s = 0.5 * Eigen::Vector3d(d(2, 1) - d(1, 2), d(0, 2) - d(2, 0), d(1, 0) - d(0, 1)).norm();
  return std::atan2(s, c);
}

}  // namespace

std::optional<Eigen::Matrix3d> procrustesRotation(const Eigen::Matrix3d& cross_covariance) {
  // With the reflection guard [Umeyama 1991, eq. (39)] the third axis follows from the first
  // two, so rank 2 is enough.
  const detail::Procrustes p = detail::procrustes(cross_covariance);
  if (!std::isfinite(p.largest) || !(p.largest > 0.0) || p.second <= 1e-12 * p.largest) return std::nullopt;
  return p.rotation;
}

std::optional<Eigen::Matrix3d> twoMoveRotation(const Eigen::Vector3d& tool_move_1_mm,
                                               const Eigen::Vector3d& sensor_shift_1_mm,
                                               const Eigen::Vector3d& tool_move_2_mm,
                                               const Eigen::Vector3d& sensor_shift_2_mm) {
  if (tool_move_1_mm.norm() <= 0.0 || tool_move_2_mm.norm() <= 0.0 ||
      sensor_shift_1_mm.norm() <= 0.0 || sensor_shift_2_mm.norm() <= 0.0) {
    return std::nullopt;
  }
  // Tool triad: the two move directions and their cross product.
  Eigen::Matrix3d u;
  u.col(0) = tool_move_1_mm.normalized();
  u.col(1) = tool_move_2_mm.normalized();
  u.col(2) = u.col(0).cross(u.col(1));
  // Sensor triad: the board moves opposite to the sensor, so -shift is the move's direction.
  Eigen::Matrix3d v;
  v.col(0) = -sensor_shift_1_mm.normalized();
  v.col(1) = -sensor_shift_2_mm.normalized();
  v.col(2) = v.col(0).cross(v.col(1));
  if (u.col(2).norm() < 1e-9 || v.col(2).norm() < 1e-9) return std::nullopt;
  // R v_i = u_i for the three axes; for orthogonal moves U is a rotation and the nearest
  // rotation of U V^-1 equals that of U V^T (the published "axes as rows" form).
  return detail::procrustes(u * v.inverse()).rotation;
}

Eigen::Matrix3d displacementCrossCovariance(const HandEyeProblem& problem,
                                            const ObservationIndex& index,
                                            const std::vector<double>& weights) {
  const auto& obs = problem.observations;
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();  // sum_o w (robot_k - mean)(p_o - mean)^T
  for (const MarkerTrack& track : index.tracks) {
    if (track.size() < 2) continue;
    double w_sum = 0.0;
    Eigen::Vector3d p_mean = Eigen::Vector3d::Zero();
    Eigen::Vector3d r_mean = Eigen::Vector3d::Zero();
    for (int i = track.begin; i < track.end; ++i) {
      const int o = index.order[i];
      const double w = weights[o];
      w_sum += w;
      p_mean += w * obs[o].sensor_mm;
      r_mean += w * problem.robot_mm[obs[o].capture];
    }
    if (!(w_sum > 0.0)) continue;
    p_mean /= w_sum;
    r_mean /= w_sum;
    for (int i = track.begin; i < track.end; ++i) {
      const int o = index.order[i];
      sum += weights[o] * (problem.robot_mm[obs[o].capture] - r_mean) *
             (obs[o].sensor_mm - p_mean).transpose();
    }
  }
  // b_o = -base_R_tool^T (robot_k - mean): (2) written as R a_o = b_o.
  return -problem.base_R_tool.transpose() * sum;
}

namespace {

// The observations of markers seen >= 2 times, contiguous in track order (one range per
// marker) and centred on their overall means (the means cancel in (3); centring keeps the sums
// well conditioned).
struct FitItem {
  Eigen::Vector3d p, r;  ///< sensor_p and robot_k, centred
  double omega;          ///< prior weight
  int o;                 ///< observation index
};
struct FitRange {
  int begin, end;
};
struct FitData {
  std::vector<FitItem> items;
  std::vector<FitRange> ranges;
};

FitData centredTracks(const HandEyeProblem& problem, const ObservationIndex& index) {
  const auto& obs = problem.observations;
  FitData data;
  data.items.reserve(obs.size());
  Eigen::Vector3d p_centre = Eigen::Vector3d::Zero(), r_centre = Eigen::Vector3d::Zero();
  for (const MarkerTrack& track : index.tracks) {
    if (track.size() < 2) continue;
    const int begin = static_cast<int>(data.items.size());
    data.ranges.push_back({begin, begin + track.size()});
    for (int i = track.begin; i < track.end; ++i) {
      const int o = index.order[i];
      data.items.push_back({obs[o].sensor_mm, problem.robot_mm[obs[o].capture], obs[o].weight, o});
      p_centre += obs[o].sensor_mm;
      r_centre += problem.robot_mm[obs[o].capture];
    }
  }
  if (data.items.empty()) return data;
  p_centre /= static_cast<double>(data.items.size());
  r_centre /= static_cast<double>(data.items.size());
  for (FitItem& it : data.items) {
    it.p -= p_centre;
    it.r -= r_centre;
  }
  return data;
}

// (3) in closed form for the weights v = omega * robust:
// H = -B^T sum_j sum_o v (r - mean r)(p - mean p)^T.
std::optional<Eigen::Matrix3d> weightedProcrustes(const FitData& data, const std::vector<double>& robust,
                                                  const Eigen::Matrix3d& base_R_tool) {
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (const FitRange& range : data.ranges) {
    double v_sum = 0.0;
    Eigen::Vector3d p_mean = Eigen::Vector3d::Zero(), r_mean = Eigen::Vector3d::Zero();
    Eigen::Matrix3d rp = Eigen::Matrix3d::Zero();
    for (int i = range.begin; i < range.end; ++i) {
      const FitItem& it = data.items[i];
      const double v = it.omega * robust[i];
      v_sum += v;
      p_mean += v * it.p;
      r_mean += v * it.r;
      rp += v * it.r * it.p.transpose();
    }
    if (v_sum > 0.0) sum += rp - r_mean * p_mean.transpose() / v_sum;
  }
  return procrustesRotation(-base_R_tool.transpose() * sum);
}

// Residuals e_o about each marker's weighted mean (norms in `e_norm`) and in units of their
// expected spread (`z`): with prior weights omega and current weights v,
//   Var(y_o - mean) / sigma^2 = 1/omega_o - 2 v_o / (omega_o V) + sum_i v_i^2 / (omega_i V^2).
// Returns the robust scale (median of z over kChi3Median, at least min_scale_mm); nullopt
// when no marker has weight left.
std::optional<double> normalisedResiduals(const FitData& data, const std::vector<double>& robust,
                                          const Eigen::Matrix3d& base_R_sensor, double min_scale_mm,
                                          std::vector<double>& e_norm, std::vector<double>& z) {
  std::vector<double> scratch;
  scratch.reserve(data.items.size());
  std::vector<Eigen::Vector3d> y;
  for (const FitRange& range : data.ranges) {
    double v_sum = 0.0, v2_over_omega = 0.0;
    Eigen::Vector3d y_mean = Eigen::Vector3d::Zero();
    y.resize(static_cast<std::size_t>(range.end - range.begin));
    for (int i = range.begin; i < range.end; ++i) {
      const FitItem& it = data.items[i];
      const double v = it.omega * robust[i];
      y[i - range.begin] = base_R_sensor * it.p + it.r;
      v_sum += v;
      v2_over_omega += v * robust[i];
      y_mean += v * y[i - range.begin];
    }
    if (!(v_sum > 0.0)) continue;
    y_mean /= v_sum;
    for (int i = range.begin; i < range.end; ++i) {
      const double omega = data.items[i].omega, v = omega * robust[i];
      const double spread2 = std::max(1.0 / omega - 2.0 * v / (omega * v_sum) + v2_over_omega / (v_sum * v_sum),
                                      1e-12 / omega);
      e_norm[i] = (y[i - range.begin] - y_mean).norm();
      z[i] = e_norm[i] / std::sqrt(spread2);
      scratch.push_back(z[i]);
    }
  }
  if (scratch.empty()) return std::nullopt;
  const auto mid = scratch.begin() + static_cast<std::ptrdiff_t>(scratch.size() / 2);
  std::nth_element(scratch.begin(), mid, scratch.end());
  return std::max(*mid / kChi3Median, min_scale_mm);
}

// The converged fit: weights, outliers (beyond outlier_threshold_sigma), the markers and the
// captures (at least half of their observations) they concern, RMS of the inliers.
RotationFit summariseFit(const HandEyeProblem& problem, const ObservationIndex& index, const FitData& data,
                         const std::vector<double>& robust, const std::vector<double>& e_norm,
                         const std::vector<double>& z, double scale, double outlier_threshold_sigma) {
  const auto& obs = problem.observations;
  RotationFit fit;
  fit.scale_mm = scale;
  fit.robust_weights.assign(obs.size(), 0.0);
  std::vector<int> capture_used(index.captures, 0), capture_outliers(index.captures, 0);
  double sum_sq = 0.0;
  int inliers = 0;
  for (std::size_t i = 0; i < data.items.size(); ++i) {
    const int o = data.items[i].o;
    fit.robust_weights[o] = robust[i];
    ++fit.observations_used;
    ++capture_used[obs[o].capture];
    const double sigmas = z[i] / scale;
    if (sigmas > outlier_threshold_sigma) {
      fit.outliers.push_back({o, obs[o].capture, obs[o].marker, e_norm[i], sigmas, robust[i]});
      fit.outlier_markers.push_back(obs[o].marker);
      ++capture_outliers[obs[o].capture];
    } else {
      sum_sq += e_norm[i] * e_norm[i];
      ++inliers;
    }
  }
  std::sort(fit.outliers.begin(), fit.outliers.end(),
            [](const ObservationOutlier& a, const ObservationOutlier& b) { return a.observation < b.observation; });
  fit.rms_mm = inliers > 0 ? std::sqrt(sum_sq / inliers) : 0.0;
  std::sort(fit.outlier_markers.begin(), fit.outlier_markers.end());
  fit.outlier_markers.erase(std::unique(fit.outlier_markers.begin(), fit.outlier_markers.end()),
                            fit.outlier_markers.end());
  for (int k = 0; k < index.captures; ++k) {
    if (capture_outliers[k] > 0 && 2 * capture_outliers[k] >= capture_used[k]) fit.outlier_captures.push_back(k);
  }
  return fit;
}

}  // namespace

std::optional<RotationFit> fitRotation(const HandEyeProblem& problem,
                                       const ObservationIndex& index,
                                       const RotationFitOptions& options) {
  const Eigen::Matrix3d& base_R_tool = problem.base_R_tool;
  const FitData data = centredTracks(problem, index);
  const int m = static_cast<int>(data.items.size());
  if (m == 0) return std::nullopt;
  std::vector<double> robust(m, 1.0), z(m, 0.0), e_norm(m, 0.0);

  const RobustLoss final_loss = options.loss;
  RobustLoss stage = final_loss == RobustLoss::tukey ? RobustLoss::huber : final_loss;
  const double final_threshold = options.loss_threshold_sigma > 0.0 ? options.loss_threshold_sigma
                                                                    : defaultLossThreshold(final_loss);
  double threshold = stage == final_loss ? final_threshold : defaultLossThreshold(stage);

  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  bool converged = false;
  double scale = options.min_scale_mm;
  int iteration = 0;
  for (; iteration < std::max(1, options.max_iterations); ++iteration) {
    const auto next = weightedProcrustes(data, robust, base_R_tool);
    if (!next) return std::nullopt;
    const double change = iteration == 0 ? INFINITY : rotationAngle(*next, rotation);
    rotation = *next;
    const auto robust_scale = normalisedResiduals(data, robust, base_R_tool * rotation, options.min_scale_mm, e_norm, z);
    if (!robust_scale) return std::nullopt;
    scale = *robust_scale;
    if (stage == RobustLoss::none) {
      converged = true;
      break;
    }
    double weight_change = 0.0;
    for (int i = 0; i < m; ++i) {
      const double w = robustWeight(stage, z[i] / scale, threshold);
      weight_change = std::max(weight_change, std::abs(w - robust[i]));
      robust[i] = w;
    }
    // Converged when R no longer moves, or when the weights no longer change (the next R
    // would then differ by a negligible fraction of the down-weighted residuals' pull).
    if (change < options.convergence_rad || weight_change < options.weight_tolerance) {
      if (stage == final_loss) {
        converged = true;
        break;
      }
      stage = final_loss;  // Tukey after Huber
      threshold = final_threshold;
    }
  }
  if (!converged) return std::nullopt;
  RotationFit fit = summariseFit(problem, index, data, robust, e_norm, z, scale, options.outlier_threshold_sigma);
  fit.tool_R_sensor = rotation;
  fit.iterations = iteration + 1;
  return fit;
}

}  // namespace gantrycal::calib
