#pragma once
// How a controller counts its axes against a right-handed base frame (dataset.yaml's
// `robot_axes`, docs/dataset-format.md): entry i names the base axis, with its sign, that the
// controller's i-th coordinate measures. [x, y, -z]: the third number counts downwards, base
// z = -third. Every solve works in the right-handed base frame; a left-handed controller frame
// (one axis negated, two exchanged) cannot be expressed by a rotation, so it is converted when
// read, and what goes back to the controller is converted back:
//
//   p_base = M p_controller,   p_controller = M^T p_base,   M = [s_0 e_a0 | s_1 e_a1 | s_2 e_a2].
#include <Eigen/Core>

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace gantrycal::calib {

struct RobotAxes {
  std::array<int, 3> axis{0, 1, 2};   ///< the base axis (0 x, 1 y, 2 z) of controller coordinate i
  std::array<int, 3> sign{1, 1, 1};   ///< +1 or -1

  /// M: base = M * controller (a signed permutation).
  Eigen::Matrix3d baseFromController() const;
  Eigen::Vector3d toBase(const Eigen::Vector3d& controller) const { return baseFromController() * controller; }
  Eigen::Vector3d toController(const Eigen::Vector3d& base) const {
    return baseFromController().transpose() * base;
  }
  bool identity() const { return axis == std::array<int, 3>{0, 1, 2} && sign == std::array<int, 3>{1, 1, 1}; }
  /// The controller's frame is left-handed (det M = -1).
  bool leftHanded() const { return baseFromController().determinant() < 0.0; }
  /// "[x, y, -z]".
  std::string toString() const;
};

/// Reads three entries such as {"x", "y", "-z"} (each of x, y, z once, optionally signed, case
/// ignored). On failure, nullopt and `*why` says what is wrong.
std::optional<RobotAxes> parseRobotAxes(const std::vector<std::string>& entries, std::string* why = nullptr);

}  // namespace gantrycal::calib
