#pragma once
// Noise levels: the priors a user states for the cell, what the residuals measure, and the
// levels the solve uses (the larger of the two where the residuals have the degrees of freedom
// to measure it: a solve on a few captures cannot prove that a cell is better than its spec).
#include "gantrycal/calib/observation_index.h"
#include "gantrycal/calib/types.h"

#include <Eigen/Core>

#include <vector>

namespace gantrycal::calib {

/// 1-sigma noise per axis, mm. Defaults: a good structured-light cell.
struct NoiseModel {
  double sensor_sigma_mm = 0.01;   ///< a marker's 3D position in one capture (weight 1)
  double robot_sigma_mm = 0.01;    ///< a recorded robot position vs. where the TCP really was
  double contact_sigma_mm = 0.03;  ///< a touched marker's base position (touch repeatability)
  /// A marker's position error that repeats in every capture (extraction bias, print defects),
  /// per axis, mm: invisible in the displacements, it shifts a touched marker's prediction. The
  /// pipeline sets it from the board fit's residual (board_pitch.h); 0: none. Used only in the
  /// checks' predicted error.
  double marker_bias_sigma_mm = 0.0;
};

/// One noise level: prior, measured (when it could be) and the level used.
struct NoiseLevel {
  double prior_mm = 0.0;
  double measured_mm = 0.0;  ///< 0 when not measured (dof == 0)
  int dof = 0;               ///< degrees of freedom of the measurement
  double used_mm = 0.0;      ///< max(prior, measured) when dof >= the minimum, else prior
};

struct NoiseReport {
  NoiseLevel sensor;
  NoiseLevel robot;
  NoiseLevel contact;
};

/// Measures sensor and robot noise from the displacement residuals of a rotation fit.
///
/// With e_o = base_R_tool * R * (sensor_p_o - mean_j) + (robot_k - mean_j) the residual of
/// observation o (capture k) about the mean of its marker j, the part shared by all markers of
/// a capture (its mean over the markers, e_k) carries the robot's error of capture k; what is
/// left (e_o - e_k) is the sensor's. For M markers seen in all N captures the within-capture
/// part has 3 (M - 1)(N - 1) degrees of freedom, the capture part 3 (N - 1) - 3 (the rotation),
/// and E|e_k|^2 = 3 (robot^2 + sensor^2 / M).
/// `use[o]` false leaves observation o out (outliers, markers seen once).
NoiseReport measureDisplacementNoise(const HandEyeProblem& problem, const ObservationIndex& index,
                                     const Eigen::Matrix3d& tool_R_sensor,
                                     const std::vector<char>& use, const NoiseModel& prior);

}  // namespace gantrycal::calib
