#pragma once
// Synthetic hand-eye problems with known truth, for tests and benchmarks: a flat grid board
// fixed in base, a sensor carried by a gantry, Gaussian noise on every measured quantity.
#include "gantrycal/calib/eye_in_hand/problem.h"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace gantrycal::calib {

struct SyntheticScene {
  // Truth
  Eigen::Matrix3d tool_R_sensor = Eigen::Matrix3d::Identity();
  Eigen::Vector3d tool_t_sensor_mm = Eigen::Vector3d::Zero();
  Eigen::Matrix3d base_R_tool = Eigen::Matrix3d::Identity();

  // Board: marker id row * cols + col at base_board_mm + base_R_board * (col, row, 0) * spacing
  int rows = 7;
  int cols = 9;
  double spacing_mm = 15.0;
  Eigen::Matrix3d base_R_board = Eigen::Matrix3d::Identity();
  Eigen::Vector3d base_board_mm = Eigen::Vector3d::Zero();

  /// Recorded (commanded) TCP positions of the captures.
  std::vector<Eigen::Vector3d> robot_mm;
  std::vector<int> contact_markers;
  std::vector<int> check_markers;

  // Noise, 1 sigma per axis
  double sensor_sigma_mm = 0.01;
  double robot_sigma_mm = 0.01;
  double contact_sigma_mm = 0.03;

  /// The gantry's true axes: a commanded position c is reached at
  /// robot_mm[0] + gantry_axes * (c - robot_mm[0]) (identity: a perfect gantry).
  Eigen::Matrix3d gantry_axes = Eigen::Matrix3d::Identity();
  /// The sensor's own metric error: it reports stretch * p for a point at p (sensor frame;
  /// identity: exact; 0.995 I: every length 0.5 % short). The oracle sees the true points.
  Eigen::Matrix3d sensor_stretch = Eigen::Matrix3d::Identity();
};

/// The cell of the issue: 7 x 9 board at 15 mm, sensor ~400 mm above it, looking down;
/// `captures` positions (a reference at [270, 370, 347] and moves of `move_mm` in the XY plane
/// at directions spread over half a circle: 3 captures are the reference, +X and +Y);
/// `contacts` touched markers spread over the board (corners first, at most 15); 16 checks at
/// other markers; noise: markers 0.01, robot 0.01, contacts 0.03 mm.
SyntheticScene goodCellScene(int captures = 3, double move_mm = 60.0, int contacts = 4);

/// `scene` with its captures replaced: the first one's robot position, then one capture per move
/// (each a translation from the first, mm).
SyntheticScene withMoves(SyntheticScene scene, const std::vector<Eigen::Vector3d>& moves);

/// True base position of every marker, indexed by id.
std::vector<Eigen::Vector3d> markerBasePositions(const SyntheticScene& scene);

/// One draw: every marker in every capture, contacts and checks, with noise from independent
/// streams seeded by (seed, stream), so that `exact_markers` (the sensor's noise left out,
/// everything else the same draw) gives the oracle of the same draw.
HandEyeProblem makeSyntheticProblem(const SyntheticScene& scene, std::uint32_t seed,
                                    bool exact_markers = false);

/// Angle of R_a R_b^T, degrees.
double rotationErrorDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

/// The sensor's working volume, a box in the sensor frame (mm), sampled on a grid.
struct WorkingVolume {
  Eigen::Vector3d min_mm = Eigen::Vector3d(-150.0, -110.0, 300.0);
  Eigen::Vector3d max_mm = Eigen::Vector3d(150.0, 110.0, 500.0);
  int samples_per_axis = 5;
};

struct VolumeError {
  double mean_mm = 0.0;
  double max_mm = 0.0;
};

/// |(R_est p + t_est) - (R p + t)| over the working volume's grid: what an estimated
/// tool_T_sensor errs by anywhere the sensor sees.
VolumeError workingVolumeError(const Eigen::Matrix3d& tool_R_sensor_est,
                               const Eigen::Vector3d& tool_t_sensor_est,
                               const Eigen::Matrix3d& tool_R_sensor_true,
                               const Eigen::Vector3d& tool_t_sensor_true,
                               const WorkingVolume& volume = {});

/// The same for a sensor that measures `stretch` * p for a true point p, calibrated with the
/// sensor correction `correction` (sensor_scale.h): |(R_est C S p + t_est) - (R p + t)| over the
/// working volume's true points p.
VolumeError workingVolumeError(const Eigen::Matrix3d& tool_R_sensor_est, const Eigen::Vector3d& tool_t_sensor_est,
                               const Eigen::Matrix3d& correction, const Eigen::Matrix3d& tool_R_sensor_true,
                               const Eigen::Vector3d& tool_t_sensor_true, const Eigen::Matrix3d& stretch,
                               const WorkingVolume& volume = {});

}  // namespace gantrycal::calib
