#pragma once
// Internal: number formatting for result messages (no I/O).
#include <Eigen/Core>

#include <cmath>
#include <cstdio>
#include <string>

namespace gantrycal::calib::detail {

/// `value` with `digits` decimals.
inline std::string num(double value, int digits = 3) {
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  if (std::isnan(value)) return "nan";
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, value);
  return buffer;
}

/// "[x, y, z]" with `digits` decimals.
inline std::string vec(const Eigen::Vector3d& v, int digits = 3) {
  return "[" + num(v.x(), digits) + ", " + num(v.y(), digits) + ", " + num(v.z(), digits) + "]";
}

/// "base X" / "base -Y" for a unit base axis, otherwise the vector.
inline std::string axisName(const Eigen::Vector3d& direction) {
  static const char* names[] = {"X", "Y", "Z"};
  for (int i = 0; i < 3; ++i) {
    if (std::abs(std::abs(direction(i)) - 1.0) < 1e-9) {
      return std::string("base ") + (direction(i) < 0 ? "-" : "") + names[i];
    }
  }
  return "direction " + vec(direction, 3);
}

}  // namespace gantrycal::calib::detail
