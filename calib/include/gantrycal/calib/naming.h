#pragma once
// How calib's messages name what they are about. calib knows captures, contacts and checks by
// their index in HandEyeProblem and markers by their id; the caller knows what the user calls
// them (the pipeline: capture ids, grid [row, col], dataset.yaml's contacts[i]). The result
// structs carry the indices themselves (SolveResult::concerns, ContactResult, CheckResult...);
// the Naming only decides how the human message spells them.
#include <Eigen/Core>

#include <functional>
#include <string>

namespace gantrycal::calib {

struct Naming {
  /// Each returns the whole phrase; an empty function gives the default shown.
  std::function<std::string(int capture)> capture;  ///< "capture 3"
  std::function<std::string(int marker)> marker;    ///< "marker 17"
  std::function<std::string(int contact)> contact;  ///< "contact 2"
  std::function<std::string(int check)> check;      ///< "check 0"
  /// A direction and a robot position in base, as the user's controller counts its axes (the
  /// pipeline: robot_axes): "base Y" (or "direction [..]") and "robot [270.0, 430.0, 347.0]".
  std::function<std::string(const Eigen::Vector3d& base_direction)> direction;
  std::function<std::string(const Eigen::Vector3d& base_mm)> robot_position;

  std::string ofCapture(int k) const;
  std::string ofMarker(int id) const;
  std::string ofContact(int c) const;
  std::string ofCheck(int c) const;
  std::string ofDirection(const Eigen::Vector3d& base_direction) const;
  std::string ofRobotPosition(const Eigen::Vector3d& base_mm) const;
};

}  // namespace gantrycal::calib
