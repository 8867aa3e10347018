#pragma once
// Rotation tool_R_sensor from marker displacements between captures.
//
// Model (eye in hand, from (1) in types.h): a marker j fixed in base, seen in captures a and b,
//
//   base_R_tool * R * (sensor_p_jb - sensor_p_ja) = -(robot_b - robot_a)                   (2)
//
// Every pair of captures and every marker seen in both is used. With w_a, w_b the weights of
// the two observations and W_j the sum over the marker's captures, the weighted sum of the
// pair residuals of (2) equals the weighted sum of the residuals about each marker's mean,
//
//   sum_{a<b} w_a w_b / W_j |y_a - y_b|^2 = W_j sum_a w_a |y_a - mean_w(y)|^2 / W_j,       (3)
//   y_a = base_R_tool * R * sensor_p_ja + robot_a,
//
// so all pairs cost O(observations), not O(captures^2), and the least-squares rotation is the
// orthogonal Procrustes solution on the centred data (for equal sensor noise it is also the
// maximum-likelihood rotation with each marker's base position unknown).
#include "gantrycal/calib/eye_in_hand/observation_index.h"
#include "gantrycal/calib/common/robust_loss.h"
#include "gantrycal/calib/eye_in_hand/problem.h"

#include <Eigen/Core>

#include <optional>
#include <vector>

namespace gantrycal::calib {

/// Weighted orthogonal Procrustes [K. S. Arun, T. S. Huang, S. D. Blostein, "Least-squares
/// fitting of two 3-D point sets", IEEE TPAMI 9(5), 1987; S. Umeyama, "Least-squares estimation
/// of transformation parameters between two point patterns", IEEE TPAMI 13(4), 1991]:
/// the rotation R minimising sum_i w_i |R a_i - b_i|^2, given H = sum_i w_i b_i a_i^T.
/// With H = U S V^T, R = U diag(1, 1, det(U V^T)) V^T (the reflection guard). Returns nullopt
/// when H has rank < 2 (fewer than two independent directions: R is not determined).
std::optional<Eigen::Matrix3d> procrustesRotation(const Eigen::Matrix3d& cross_covariance);

/// The published construction from two moves: the rotation maps the sensor's view of each move
/// onto the move. For a tool move m the board is seen to shift by s = -R^T m, so the sensor
/// directions -s1/|s1|, -s2/|s2| and their cross product are the images of m1/|m1|, m2/|m2| and
/// their cross product; R = U V^-1 for those triads, orthonormalised (nearest rotation, SVD).
/// Returns nullopt when either move or shift is zero or the two are parallel.
std::optional<Eigen::Matrix3d> twoMoveRotation(const Eigen::Vector3d& tool_move_1_mm,
                                               const Eigen::Vector3d& sensor_shift_1_mm,
                                               const Eigen::Vector3d& tool_move_2_mm,
                                               const Eigen::Vector3d& sensor_shift_2_mm);

struct RotationFitOptions {
  RobustLoss loss = RobustLoss::huber;
  /// c of the loss on the 3D residual norm in sigma; 0: defaultLossThreshold(loss).
  double loss_threshold_sigma = 0.0;
  double outlier_threshold_sigma = 5.0;  ///< residuals beyond are named as outliers
  /// Floor of the robust residual scale, mm (the solve passes a fraction of its noise prior,
  /// so noise-free data does not turn rounding into outliers).
  double min_scale_mm = 1e-9;
  int max_iterations = 100;
  double convergence_rad = 1e-11;  ///< stop when R changes by less than this,
  double weight_tolerance = 1e-4;  ///< or when no robust weight changes by more than this
};

/// An observation the robust fit named as an outlier.
struct ObservationOutlier {
  int observation = 0;  ///< index into HandEyeProblem::observations
  int capture = 0;
  int marker = 0;
  double residual_mm = 0.0;     ///< |e_o|, about its marker's weighted mean
  double residual_sigma = 0.0;  ///< |e_o| over its expected spread
  double weight = 0.0;          ///< final robust weight
};

struct RotationFit {
  Eigen::Matrix3d tool_R_sensor = Eigen::Matrix3d::Identity();
  /// Final robust weight of each observation; 0 for observations not used (marker seen once).
  std::vector<double> robust_weights;
  std::vector<ObservationOutlier> outliers;
  std::vector<int> outlier_markers;   ///< markers with at least one outlier observation
  std::vector<int> outlier_captures;  ///< captures where at least half the observations are
  double scale_mm = 0.0;     ///< robust scale of the residuals (per axis, median based)
  double rms_mm = 0.0;       ///< RMS of |e_o| over the inliers
  int observations_used = 0;
  int iterations = 0;
};

/// The rotation from all pairs of captures (2) by iteratively reweighted weighted Procrustes:
/// each iteration solves (3) in closed form with the current weights, then reweights each
/// observation by `options.loss` on its residual about its marker's weighted mean (with the
/// robust scale re-estimated from the median). For Tukey the reweighting starts with Huber
/// (at Huber's default threshold) and switches to Tukey once that has converged.
/// Returns nullopt when the data determine no rotation (rank < 2) or IRLS did not converge.
std::optional<RotationFit> fitRotation(const HandEyeProblem& problem,
                                       const ObservationIndex& index,
                                       const RotationFitOptions& options = {});

/// Cross-covariance H of (3) for the given observation weights (0 leaves one out):
/// H = sum_o w_o b_o a_o^T, a_o = sensor_p_o - mean_j, b_o = -base_R_tool^T (robot_k - mean_j).
Eigen::Matrix3d displacementCrossCovariance(const HandEyeProblem& problem,
                                            const ObservationIndex& index,
                                            const std::vector<double>& weights);

}  // namespace gantrycal::calib
