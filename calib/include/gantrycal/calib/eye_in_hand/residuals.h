#pragma once
// Residual tables of a solution: displacements (per capture pair, per marker), and predicted
// base positions of touched markers (contacts, checks).
#include "gantrycal/calib/eye_in_hand/observation_index.h"
#include "gantrycal/calib/eye_in_hand/problem.h"

#include <Eigen/Core>

#include <optional>
#include <vector>

namespace gantrycal::calib {

/// Residual of (2) over the markers seen in both captures of a pair, in base, mm.
struct PairResidual {
  int capture_a = 0;
  int capture_b = 0;
  int markers = 0;
  double robot_move_mm = 0.0;  ///< |robot_b - robot_a|
  double rms_mm = 0.0;
  double max_mm = 0.0;
  int max_marker = 0;  ///< the marker with the largest residual
  /// Mean residual vector: the part shared by all markers (the robot's error, or the gantry's).
  Eigen::Vector3d mean_mm = Eigen::Vector3d::Zero();
};

/// Residual of (2) over all pairs of captures that see one marker, mm.
struct MarkerResidual {
  int marker = 0;
  int pairs = 0;
  double rms_mm = 0.0;
  double max_mm = 0.0;
};

struct DisplacementResiduals {
  std::vector<PairResidual> pairs;      ///< every pair of captures sharing a marker
  std::vector<MarkerResidual> markers;  ///< every marker seen in >= 2 captures
  double rms_mm = 0.0;
  double max_mm = 0.0;
};

/// The tables for rotation `tool_R_sensor`; `use[o]` false leaves observation o out.
DisplacementResiduals displacementResiduals(const HandEyeProblem& problem,
                                            const ObservationIndex& index,
                                            const Eigen::Matrix3d& tool_R_sensor,
                                            const std::vector<char>& use);

/// Base position of a marker predicted by (1), averaged over the captures where it is seen.
struct BasePrediction {
  int captures = 0;  ///< 0: not seen (then nothing else is set)
  Eigen::Vector3d base_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d sensor_mean_mm = Eigen::Vector3d::Zero();  ///< weighted mean sensor_p
  double weight_sum = 0.0;
  double robot_weight_sq = 0.0;  ///< sum (w_k / W)^2: robot noise variance factor of the mean
};

BasePrediction predictBasePosition(const HandEyeProblem& problem, const ObservationIndex& index,
                                   int marker, const Eigen::Matrix3d& tool_R_sensor,
                                   const Eigen::Vector3d& tool_t_sensor_mm,
                                   const std::vector<char>& use);

}  // namespace gantrycal::calib
