#pragma once
// Small text helpers of the simulator's messages (simulator.cpp, simulator_options.cpp).
#include <Eigen/Core>

#include <sstream>
#include <stdexcept>
#include <string>

namespace gantrycal::pipeline::sim {

/// Bad simulator options: the message says what is wrong and how to fix it.
[[noreturn]] inline void bad(const std::string& what) { throw std::invalid_argument(what); }

/// `v` as a stream prints it (6 significant digits).
inline std::string fmtNumber(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

inline std::string fmtVector(const Eigen::Vector3d& v) {
  return "[" + fmtNumber(v.x()) + ", " + fmtNumber(v.y()) + ", " + fmtNumber(v.z()) + "]";
}

}  // namespace gantrycal::pipeline::sim
