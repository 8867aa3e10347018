#include "gantrycal/calib/eye_in_hand/synthetic.h"
#include "gantrycal/calib/angles.h"

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <random>

namespace gantrycal::calib {
namespace {

// An independent stream per noise source, so leaving one out keeps the others' draws.
std::mt19937 stream(std::uint32_t seed, std::uint32_t id) {
  std::seed_seq seq{seed, id, 0x9e3779b9u};
  return std::mt19937(seq);
}

Eigen::Vector3d gaussian(std::mt19937& rng, double sigma) {
  std::normal_distribution<double> n(0.0, 1.0);
  const double x = n(rng), y = n(rng), z = n(rng);
  return sigma * Eigen::Vector3d(x, y, z);
}

}  // namespace

SyntheticScene withMoves(SyntheticScene scene, const std::vector<Eigen::Vector3d>& moves) {
  const Eigen::Vector3d reference = scene.robot_mm[0];
  scene.robot_mm = {reference};
  for (const auto& m : moves) scene.robot_mm.push_back(reference + m);
  return scene;
}

SyntheticScene goodCellScene(int captures, double move_mm, int contacts) {
  SyntheticScene s;
  // Sensor looking down (its z along base -z), turned and tilted a little on the head.
  s.tool_R_sensor = (Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()) *
                     Eigen::AngleAxisd(0.40, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()) *
                     Eigen::AngleAxisd(-0.03, Eigen::Vector3d::UnitX()))
                        .toRotationMatrix();
  s.tool_t_sensor_mm = Eigen::Vector3d(35.0, -62.0, 58.0);
  const Eigen::Vector3d reference(270.0, 370.0, 347.0);
  // Board (120 x 90 mm) centred under the sensor at the reference pose, ~400 mm away.
  s.base_R_board = Eigen::AngleAxisd(0.17, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d centre = reference + s.tool_t_sensor_mm;
  s.base_board_mm = Eigen::Vector3d(centre.x(), centre.y(), 4.0) -
                    s.base_R_board * Eigen::Vector3d(60.0, 45.0, 0.0);
  s.robot_mm.push_back(reference);
  const int moves = std::max(captures - 1, 0);
  for (int i = 0; i < moves; ++i) {
    // Directions spread over half a circle; 2 moves are +X and +Y.
    const double a = moves <= 2 ? i * kPi / 2.0 : i * kPi / moves;
    s.robot_mm.push_back(reference + move_mm * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0));
  }
  // Contacts: rows {0, 3, 6} x cols {0, 2, 4, 6, 8}, corners first, then centre and edges.
  const int order[][2] = {{0, 0}, {0, 8}, {6, 0}, {6, 8}, {3, 4}, {0, 4}, {6, 4}, {3, 0},
                          {3, 8}, {0, 2}, {6, 6}, {3, 2}, {3, 6}, {0, 6}, {6, 2}};
  for (int c = 0; c < std::min(contacts, 15); ++c) {
    s.contact_markers.push_back(order[c][0] * s.cols + order[c][1]);
  }
  for (const int row : {1, 2, 4, 5}) {
    for (const int col : {1, 3, 5, 7}) s.check_markers.push_back(row * s.cols + col);
  }
  return s;
}

std::vector<Eigen::Vector3d> markerBasePositions(const SyntheticScene& scene) {
  std::vector<Eigen::Vector3d> positions;
  positions.reserve(static_cast<std::size_t>(scene.rows) * scene.cols);
  for (int row = 0; row < scene.rows; ++row) {
    for (int col = 0; col < scene.cols; ++col) {
      positions.push_back(scene.base_board_mm +
                          scene.base_R_board * Eigen::Vector3d(col * scene.spacing_mm, row * scene.spacing_mm, 0.0));
    }
  }
  return positions;
}

HandEyeProblem makeSyntheticProblem(const SyntheticScene& scene, std::uint32_t seed,
                                    bool exact_markers) {
  std::mt19937 robot_rng = stream(seed, 1), contact_rng = stream(seed, 2),
               check_rng = stream(seed, 3), marker_rng = stream(seed, 4);
  HandEyeProblem problem;
  problem.base_R_tool = scene.base_R_tool;
  problem.robot_mm = scene.robot_mm;
  const std::vector<Eigen::Vector3d> markers = markerBasePositions(scene);
  const Eigen::Vector3d origin = scene.robot_mm.empty() ? Eigen::Vector3d::Zero() : scene.robot_mm[0];
  const Eigen::Matrix3d axes_inv = scene.gantry_axes.inverse();
  const Eigen::Matrix3d sensor_R_base = (scene.base_R_tool * scene.tool_R_sensor).transpose();
  for (std::size_t k = 0; k < scene.robot_mm.size(); ++k) {
    // Where the TCP really was: the gantry's true axes, plus its repeatability.
    const Eigen::Vector3d tcp = origin + scene.gantry_axes * (scene.robot_mm[k] - origin) +
                                gaussian(robot_rng, scene.robot_sigma_mm);
    for (std::size_t j = 0; j < markers.size(); ++j) {
      // (1) inverted: sensor_p = R^T (base_R_tool^T (base_p - robot) - t)
      const Eigen::Vector3d p = sensor_R_base * (markers[j] - tcp) -
                                scene.tool_R_sensor.transpose() * scene.tool_t_sensor_mm;
      const Eigen::Vector3d noise = gaussian(marker_rng, scene.sensor_sigma_mm);
      problem.observations.push_back(
          {static_cast<int>(k), static_cast<int>(j),
           exact_markers ? p : Eigen::Vector3d(scene.sensor_stretch * (p + noise)), 1.0});
    }
  }
  // A touch reads the commanded position that brings the TCP onto the marker.
  for (const int m : scene.contact_markers) {
    problem.contacts.push_back(
        {m, origin + axes_inv * (markers[m] - origin) + gaussian(contact_rng, scene.contact_sigma_mm)});
  }
  for (const int m : scene.check_markers) {
    problem.checks.push_back(
        {m, origin + axes_inv * (markers[m] - origin) + gaussian(check_rng, scene.contact_sigma_mm)});
  }
  return problem;
}

double rotationErrorDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a * b.transpose()).angle() * kDegPerRad;
}

VolumeError workingVolumeError(const Eigen::Matrix3d& tool_R_sensor_est,
                               const Eigen::Vector3d& tool_t_sensor_est,
                               const Eigen::Matrix3d& tool_R_sensor_true,
                               const Eigen::Vector3d& tool_t_sensor_true,
                               const WorkingVolume& volume) {
  const Eigen::Matrix3d identity = Eigen::Matrix3d::Identity();
  return workingVolumeError(tool_R_sensor_est, tool_t_sensor_est, identity, tool_R_sensor_true, tool_t_sensor_true,
                            identity, volume);
}

VolumeError workingVolumeError(const Eigen::Matrix3d& tool_R_sensor_est, const Eigen::Vector3d& tool_t_sensor_est,
                               const Eigen::Matrix3d& correction, const Eigen::Matrix3d& tool_R_sensor_true,
                               const Eigen::Vector3d& tool_t_sensor_true, const Eigen::Matrix3d& stretch,
                               const WorkingVolume& volume) {
  VolumeError error;
  const int n = std::max(volume.samples_per_axis, 2);
  const Eigen::Matrix3d dr = tool_R_sensor_est * correction * stretch - tool_R_sensor_true;
  const Eigen::Vector3d dt = tool_t_sensor_est - tool_t_sensor_true;
  int count = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      for (int k = 0; k < n; ++k) {
        const Eigen::Vector3d f(double(i) / (n - 1), double(j) / (n - 1), double(k) / (n - 1));
        const Eigen::Vector3d p = volume.min_mm + f.cwiseProduct(volume.max_mm - volume.min_mm);
        const double e = (dr * p + dt).norm();
        error.mean_mm += e;
        error.max_mm = std::max(error.max_mm, e);
        ++count;
      }
    }
  }
  error.mean_mm /= count;
  return error;
}

}  // namespace gantrycal::calib
