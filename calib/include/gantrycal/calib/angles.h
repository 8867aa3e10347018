#pragma once

// The one definition of pi and the degree/radian conversions used by every layer.

namespace gantrycal::calib {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDegPerRad = 180.0 / kPi;
inline constexpr double kRadPerDeg = kPi / 180.0;

constexpr double degFromRad(double rad) { return rad * kDegPerRad; }
constexpr double radFromDeg(double deg) { return deg * kRadPerDeg; }

}  // namespace gantrycal::calib
