// The controller's axes against the right-handed base frame (robot_axes.h).
#include "gantrycal/calib/robot_axes.h"

#include <Eigen/LU>

#include <cctype>

namespace gantrycal::calib {

Eigen::Matrix3d RobotAxes::baseFromController() const {
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  for (int i = 0; i < 3; ++i) m(axis[static_cast<std::size_t>(i)], i) = sign[static_cast<std::size_t>(i)];
  return m;
}

std::string RobotAxes::toString() const {
  std::string s = "[";
  for (std::size_t i = 0; i < 3; ++i) {
    if (i > 0) s += ", ";
    if (sign[i] < 0) s += "-";
    s += static_cast<char>('x' + axis[i]);
  }
  return s + "]";
}

std::optional<RobotAxes> parseRobotAxes(const std::vector<std::string>& entries, std::string* why) {
  auto refuse = [&](const std::string& text) -> std::optional<RobotAxes> {
    if (why) *why = text;
    return std::nullopt;
  };
  if (entries.size() != 3) {
    return refuse("expected 3 entries, one per controller coordinate, e.g. [x, y, -z]; got " +
                  std::to_string(entries.size()));
  }
  RobotAxes axes;
  std::array<bool, 3> used{false, false, false};
  for (std::size_t i = 0; i < 3; ++i) {
    std::string e;
    for (const char ch : entries[i]) {
      const auto c = static_cast<unsigned char>(ch);
      if (!std::isspace(c)) e += static_cast<char>(std::tolower(c));
    }
    int sign = 1;
    if (!e.empty() && (e[0] == '-' || e[0] == '+')) {
      sign = e[0] == '-' ? -1 : 1;
      e.erase(0, 1);
    }
    if (e.size() != 1 || e[0] < 'x' || e[0] > 'z') {
      return refuse("entry " + std::to_string(i + 1) + " is '" + entries[i] +
                    "'; each entry is x, y or z, with a '-' where the controller counts that axis the other way");
    }
    const int a = e[0] - 'x';
    if (used[static_cast<std::size_t>(a)]) {
      return refuse(std::string("axis ") + e + " is named twice; name each of x, y and z once");
    }
    used[static_cast<std::size_t>(a)] = true;
    axes.axis[i] = a;
    axes.sign[i] = sign;
  }
  return axes;
}

}  // namespace gantrycal::calib
