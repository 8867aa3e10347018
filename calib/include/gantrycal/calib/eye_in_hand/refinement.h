#pragma once
// Joint nonlinear least squares over rotation and translation, and the covariance of the result.
//
// Unknowns: tool_R_sensor (on SO(3)), tool_t_sensor, and the robot's error d_k of each capture
// (where the TCP really was: robot_k + d_k), with the prior d_k ~ N(0, robot_sigma^2 I). The
// robot's error is shared by all markers of a capture; modelling it keeps 63 markers from
// counting one robot position 63 times, so the rotation is weighted right against the
// contacts and its covariance is honest. Residuals (each whitened by its own sigma):
//
//   pair (j, a, b):  base_R_tool R (sensor_p_jb - sensor_p_ja) + (robot_b + d_b) - (robot_a + d_a)
//                    sensor sigma, weight w_a w_b / W_j (eq. (3) in rotation.h; exactly the
//                    maximum likelihood with each marker's base position unknown);
//   contact c:       base_R_tool (R mean_p + t) + mean_k(robot_k + d_k) - base_q_c
//                    sigma^2 = contact^2 + sensor^2 / W (the marker's position eliminated);
//   robot prior k:   d_k / robot_sigma.
//
// Robust loss on pairs and contacts. The covariance is the inverse of the Gauss-Newton normal
// matrix J^T J at the solution (robust weights applied), marginalised over the d_k.
//
// Two estimators of this model (RefineOptions::contacts_inform_rotation):
//  - joint (true): all residuals at once, the maximum likelihood. The contacts then carry as much
//    information on the rotation as the displacements (4 touches 0.03 mm apart over 150 mm vs
//    0.01 mm robot noise over 60 mm moves), which lowers the rotation error, but makes t (the
//    sensor origin, ~400 mm from the board) swing with the set of contacts used: dropping one of
//    4 moves it by 0.06 mm RMS (docs/accuracy.md), and a contact accepted with a residual of a
//    few sigma tilts the whole calibration.
//  - two-stage (false, the default): rotation and d_k from the pairs and priors alone (the
//    data with 63-fold redundancy and outlier rejection), then t by weighted least squares over
//    the contacts with the rotation and d_k fixed. Its covariance is propagated through both
//    stages (model.h: separableCovariance).
#include "gantrycal/calib/common/calibration.h"
#include "gantrycal/calib/common/noise.h"
#include "gantrycal/calib/eye_in_hand/observation_index.h"
#include "gantrycal/calib/common/robust_loss.h"
#include "gantrycal/calib/eye_in_hand/problem.h"

#include <Eigen/Core>

#include <optional>
#include <vector>

namespace gantrycal::calib {


struct RefineOptions {
  RobustLoss loss = RobustLoss::huber;
  /// c of the loss on each whitened 3D residual; 0: defaultLossThreshold(loss).
  double loss_threshold_sigma = 0.0;
  int max_iterations = 50;
  bool contacts_inform_rotation = false;  ///< true: the joint estimator (see above)
};

struct Refinement {
  Eigen::Matrix3d tool_R_sensor = Eigen::Matrix3d::Identity();
  Eigen::Vector3d tool_t_sensor_mm = Eigen::Vector3d::Zero();
  /// Covariance of (theta, t): theta in rad, tool frame (R_true = exp([theta]x) R), t in mm.
  /// Without contacts the t rows and columns are zero (t was not estimated).
  Matrix6d covariance = Matrix6d::Zero();
  bool translation_estimated = false;
  std::vector<Eigen::Vector3d> robot_correction_mm;  ///< d_k per capture
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  bool converged = false;  ///< false: hit max_iterations (the solution is still usable)
};

/// The inputs of refineHandEye and handEyeCovariance. `use[o]` false leaves an observation out;
/// `contacts` lists the contacts to use (indices into problem.contacts). problem, index, use and
/// contacts are referred to, not copied: they must outlive the call.
struct RefinementInput {
  const HandEyeProblem& problem;
  const ObservationIndex& index;
  const std::vector<char>& use;
  const std::vector<int>& contacts;
  Eigen::Matrix3d tool_R_sensor = Eigen::Matrix3d::Identity();
  Eigen::Vector3d tool_t_sensor_mm = Eigen::Vector3d::Zero();
  NoiseModel noise;
  RefineOptions options;
};

/// Refines from (input.tool_R_sensor, input.tool_t_sensor_mm). `input.contacts` empty: rotation
/// only, t is kept as given. Returns nullopt when Ceres finds no usable solution.
std::optional<Refinement> refineHandEye(const RefinementInput& input);

/// Covariance of (theta, t) of the joint model evaluated at (input.tool_R_sensor,
/// input.tool_t_sensor_mm) with the robot errors at zero (e.g. for a closed-form solution);
/// nullopt when singular. Without usable contacts the t rows and columns are zero.
std::optional<Matrix6d> handEyeCovariance(const RefinementInput& input);

/// Covariance (rad^2, tool frame) of the rotation determined by the displacements (2) alone,
/// with the robot's errors modelled as above; nullopt when the rotation is not determined.
std::optional<Eigen::Matrix3d> displacementRotationCovariance(const HandEyeProblem& problem,
                                                              const ObservationIndex& index,
                                                              const std::vector<char>& use,
                                                              const Eigen::Matrix3d& tool_R_sensor,
                                                              const NoiseModel& noise);

}  // namespace gantrycal::calib
