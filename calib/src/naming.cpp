#include "gantrycal/calib/naming.h"

#include "common/text.h"

namespace gantrycal::calib {
namespace {

std::string name(const std::function<std::string(int)>& f, const char* word, int i) {
  return f ? f(i) : std::string(word) + " " + std::to_string(i);
}

}  // namespace

std::string Naming::ofCapture(int k) const { return name(capture, "capture", k); }
std::string Naming::ofMarker(int id) const { return name(marker, "marker", id); }
std::string Naming::ofContact(int c) const { return name(contact, "contact", c); }
std::string Naming::ofCheck(int c) const { return name(check, "check", c); }
std::string Naming::ofDirection(const Eigen::Vector3d& d) const { return direction ? direction(d) : detail::axisName(d); }
std::string Naming::ofRobotPosition(const Eigen::Vector3d& p) const {
  return robot_position ? robot_position(p) : "robot " + detail::vec(p, 1);
}

}  // namespace gantrycal::calib
