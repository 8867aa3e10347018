#pragma once
// The eye-in-hand solve's measurement of the sensor's and the robot's noise from the
// displacements (the levels and their test against the priors: common/noise.h).
#include "gantrycal/calib/common/noise.h"
#include "gantrycal/calib/eye_in_hand/observation_index.h"
#include "gantrycal/calib/eye_in_hand/problem.h"

#include <Eigen/Core>

#include <vector>

namespace gantrycal::calib {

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
