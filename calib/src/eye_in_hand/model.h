#pragma once
// Internal: the residual terms of the joint model (refinement.h) and its normal equations,
// shared by the Ceres refinement, the covariance and the observability check.
#include "gantrycal/calib/common/noise.h"
#include "gantrycal/calib/eye_in_hand/observation_index.h"
#include "gantrycal/calib/common/robust_loss.h"
#include "gantrycal/calib/eye_in_hand/problem.h"
#include "common/procrustes.h"

#include <Eigen/Core>

#include <optional>
#include <utility>
#include <vector>

namespace gantrycal::calib::detail {

/// Pair (j, a, b): whitened residual k (B R dp + dr + d_b - d_a), cost (1/2) scale rho(|r|^2).
struct PairTerm {
  int capture_a = 0;
  int capture_b = 0;
  Eigen::Vector3d sensor_delta = Eigen::Vector3d::Zero();  ///< p_b - p_a
  Eigen::Vector3d robot_delta = Eigen::Vector3d::Zero();   ///< robot_b - robot_a
  double inv_sigma = 1.0;  ///< k = 1 / (sensor sigma sqrt(1/w_a + 1/w_b))
  double scale = 1.0;      ///< (w_a + w_b) / W_j: turns the pair sum into (3)
};

/// Contact c: whitened residual (B (R p_mean + t) + robot_mean + sum_k alpha_k d_k - q) / s.
struct ContactTerm {
  int contact = 0;
  Eigen::Vector3d sensor_mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d robot_mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d base_q = Eigen::Vector3d::Zero();
  std::vector<std::pair<int, double>> capture_weights;  ///< (k, alpha_k = w_k / W)
  double inv_sigma = 1.0;
};

/// Calls fn(a, b) for every pair of used observations a, b (use[o] true) of the track, a before
/// b in the index's order (ascending capture): the pairs (j, a, b) of the displacements (2).
template <typename Fn>
void forEachUsedPair(const MarkerTrack& track, const ObservationIndex& index, const std::vector<char>& use,
                     Fn&& fn) {
  for (int i = track.begin; i < track.end; ++i) {
    const int a = index.order[i];
    if (!use[a]) continue;
    for (int j = i + 1; j < track.end; ++j) {
      const int b = index.order[j];
      if (!use[b]) continue;
      fn(a, b);
    }
  }
}

std::vector<PairTerm> buildPairTerms(const HandEyeProblem& problem, const ObservationIndex& index,
                                     const std::vector<char>& use, double sensor_sigma_mm);

std::vector<ContactTerm> buildContactTerms(const HandEyeProblem& problem,
                                           const ObservationIndex& index,
                                           const std::vector<char>& use,
                                           const std::vector<int>& contacts,
                                           const NoiseModel& noise);

/// Captures that appear in any term (they get a robot-error unknown d_k).
std::vector<char> capturesInTerms(int captures, const std::vector<PairTerm>& pairs,
                                  const std::vector<ContactTerm>& contacts);

/// Where and how the model is linearised: the state (tool_R_sensor, tool_t_sensor, the d_k in
/// robot_correction; empty: all zero), the robot prior and the robust loss with its threshold.
struct Linearisation {
  Eigen::Matrix3d base_R_tool = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d tool_R_sensor = Eigen::Matrix3d::Identity();
  Eigen::Vector3d tool_t_sensor = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> robot_correction;
  double robot_sigma_mm = 1.0;
  RobustLoss loss = RobustLoss::none;
  double loss_threshold_sigma = 1.0;
};

/// Gauss-Newton normal matrix over x = (theta[3], t[3] if with_translation, d_k[3] for every
/// capture in `active`, in capture order), robust weights rho'(s) at `at`.
Eigen::MatrixXd normalMatrix(const std::vector<PairTerm>& pairs, const std::vector<ContactTerm>& contacts,
                             const std::vector<char>& active, const Linearisation& at, bool with_translation);

/// Covariance of (theta, t) of the two-stage estimator: (theta, d) from pairs and priors (normal
/// matrix H1), then t by weighted least squares over the contacts with theta, d fixed (H2).
/// Linearised, e_t = -H2^-1 J_t^T r_C - L e_x with L = H2^-1 J_t^T J_x, and the contact
/// residuals independent of the pair residuals (a marker's mean is independent of its
/// deviations), so Cov(t) = H2^-1 + L Cov(x) L^T and Cov(theta, t) = -Cov(x)_theta L^T.
std::optional<Eigen::Matrix<double, 6, 6>> separableCovariance(const std::vector<PairTerm>& pairs,
                                                               const std::vector<ContactTerm>& contacts,
                                                               const std::vector<char>& active,
                                                               const Linearisation& at);

/// t minimising the contacts' whitened residuals for fixed rotation and robot corrections.
Eigen::Vector3d contactTranslation(const std::vector<ContactTerm>& contacts,
                                   const Eigen::Matrix3d& base_R_tool,
                                   const Eigen::Matrix3d& tool_R_sensor,
                                   const std::vector<Eigen::Vector3d>& robot_correction);

/// The leading `size` x `size` block of the inverse of a symmetric positive semi-definite
/// matrix, nullopt when that block is not determined (singular Schur complement).
std::optional<Eigen::MatrixXd> marginalCovariance(const Eigen::MatrixXd& normal, int size);

}  // namespace gantrycal::calib::detail
