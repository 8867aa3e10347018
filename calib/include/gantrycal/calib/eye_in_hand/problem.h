#pragma once
// The input of the eye-in-hand solve: what the sensor saw, where the robot was, what was touched.
//
// Frames (see docs/dataset-format.md#frames): `base` is the gantry's frame, `tool` the TCP frame
// (on a gantry it only translates, so base_R_tool is constant), `sensor` the frame of the point
// cloud. The solve estimates tool_T_sensor: p_tool = tool_R_sensor * p_sensor + tool_t_sensor.
// A marker fixed in base at base_p is seen in capture k at
//
//   base_p = robot_k + base_R_tool * (tool_R_sensor * sensor_p_k + tool_t_sensor)      (1)
//
// All lengths are millimetres.
#include "gantrycal/calib/common/observations.h"

#include <Eigen/Core>

#include <vector>

namespace gantrycal::calib {

/// Everything the solve needs. Captures are the indices 0..robot_mm.size()-1.
struct HandEyeProblem {
  std::vector<Eigen::Vector3d> robot_mm;  ///< base_p_tool (TCP origin in base) of each capture
  Eigen::Matrix3d base_R_tool = Eigen::Matrix3d::Identity();  ///< constant on a gantry
  std::vector<MarkerObservation> observations;  ///< at most one per (capture, marker)
  std::vector<TouchedMarker> contacts;  ///< touched markers used to solve the translation
  std::vector<TouchedMarker> checks;    ///< touched markers only used to report the error
  /// Per check (or empty): what its base position carries beyond the touch's noise, mm^2 (a
  /// correction applied to it, e.g. for a rotary C axis); part of its expected error.
  std::vector<Eigen::Matrix3d> check_covariance_mm2;
  /// Per contact (or empty): the same for a contact (a contact touched once at a C angle other
  /// than 0, moved by the axis's offset there): it weighs the contact (extraTouchVariance).
  std::vector<Eigen::Matrix3d> contact_covariance_mm2;
};

}  // namespace gantrycal::calib
