#pragma once
// The input of the hand-eye solve: what the sensor saw, where the robot was, what was touched.
//
// Frames (see docs/dataset-format.md#frames): `base` is the gantry's frame, `tool` the TCP frame
// (on a gantry it only translates, so base_R_tool is constant), `sensor` the frame of the point
// cloud. The solve estimates tool_T_sensor: p_tool = tool_R_sensor * p_sensor + tool_t_sensor.
// A marker fixed in base at base_p is seen in capture k at
//
//   base_p = robot_k + base_R_tool * (tool_R_sensor * sensor_p_k + tool_t_sensor)      (1)
//
// All lengths are millimetres.
#include <Eigen/Core>

#include <vector>

namespace gantrycal::calib {

/// One marker as seen in one capture.
struct MarkerObservation {
  int capture = 0;  ///< index into HandEyeProblem::robot_mm
  int marker = 0;   ///< marker id (the pipeline maps grid [row, col] to row * cols + col)
  Eigen::Vector3d sensor_mm = Eigen::Vector3d::Zero();  ///< sensor_p: position in the sensor frame
  /// Relative inverse variance: this observation's noise is sensor_sigma_mm / sqrt(weight).
  double weight = 1.0;
};

/// A marker touched with the TCP: the TCP position in base while touching it.
struct TouchedMarker {
  int marker = 0;
  Eigen::Vector3d base_mm = Eigen::Vector3d::Zero();
};

/// Everything the solve needs. Captures are the indices 0..robot_mm.size()-1.
struct HandEyeProblem {
  std::vector<Eigen::Vector3d> robot_mm;  ///< base_p_tool (TCP origin in base) of each capture
  Eigen::Matrix3d base_R_tool = Eigen::Matrix3d::Identity();  ///< constant on a gantry
  std::vector<MarkerObservation> observations;  ///< at most one per (capture, marker)
  std::vector<TouchedMarker> contacts;  ///< touched markers used to solve the translation
  std::vector<TouchedMarker> checks;    ///< touched markers only used to report the error
};

}  // namespace gantrycal::calib
