#pragma once
// Internal: the C axis's geometry both mountings share (tool_axis.h's model): the tilt's
// parameters, the basis they turn, the TCP's offset (1), a touch's residual and the turn about
// the axis, templated for Ceres' jets; and the axis's fields of ToolAxisResult filled from the
// parameters.
#include "gantrycal/calib/angles.h"
#include "gantrycal/calib/c_axis/tool_axis.h"

#include <ceres/jet.h>
#include <ceres/rotation.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>

namespace gantrycal::calib::detail {

/// The plane basis of a tilt (exp([tx, ty, 0]x) applied to e_x, e_y, e_z): e1, e2, u.
template <typename T>
void tiltBasis(const T* tilt, T* e1, T* e2, T* u) {
  const T axis[3] = {tilt[0], tilt[1], T(0)};
  const T x[3] = {T(1), T(0), T(0)}, y[3] = {T(0), T(1), T(0)}, z[3] = {T(0), T(0), T(1)};
  ceres::AngleAxisRotatePoint(axis, x, e1);
  ceres::AngleAxisRotatePoint(axis, y, e2);
  ceres::AngleAxisRotatePoint(axis, z, u);
}

/// (1)'s offset (I - Rot(u, s theta)) a with a = a1 e1 + a2 e2 (u x e1 = e2, u x e2 = -e1).
template <typename T>
void tcpOffset(const T* tilt, const T* a, const T* scale, double theta_rad, T* out) {
  T e1[3], e2[3], u[3];
  tiltBasis(tilt, e1, e2, u);
  const T phi = scale[0] * T(theta_rad);
  const T c = T(1) - ceres::cos(phi), s = ceres::sin(phi);
  const T k1 = a[0] * c + a[1] * s;  // along e1: a1 (1 - cos) - (-a2) sin
  const T k2 = a[1] * c - a[0] * s;  // along e2: a2 (1 - cos) - a1 sin
  for (int i = 0; i < 3; ++i) out[i] = k1 * e1[i] + k2 * e2[i];
}

/// A touch's residual of tool_axis.h (2), whitened: (p + (I - Rot(u, s theta)) a - q_m) / sigma;
/// Ceres' parameter blocks tilt (2), a (2), s (1), q_m (3).
struct TouchCost {
  Eigen::Vector3d robot;
  double theta_rad;
  double inv_sigma;
  template <typename T>
  bool operator()(const T* tilt, const T* a, const T* scale, const T* q, T* residual) const {
    T offset[3];
    tcpOffset(tilt, a, scale, theta_rad, offset);
    for (int i = 0; i < 3; ++i) residual[i] = (T(robot(i)) + offset[i] - q[i]) * T(inv_sigma);
    return true;
  }
};

/// Rot(u, s theta) v: `v` turned about the tilt's axis u by the encoder's reading scaled.
template <typename T>
void turnAboutAxis(const T* tilt, const T* scale, double theta_rad, const T* v, T* out) {
  T e1[3], e2[3], u[3];
  tiltBasis(tilt, e1, e2, u);
  const T phi = scale[0] * T(theta_rad);
  const T w[3] = {u[0] * phi, u[1] * phi, u[2] * phi};
  ceres::AngleAxisRotatePoint(w, v, out);
}

/// sqrt(g^T C g) for the unit direction of `v` in a 2x2 covariance, or the RMS per axis when v is
/// within its noise.
inline double lengthSigma(const Eigen::Vector2d& v, const Eigen::Matrix2d& c) {
  const double rms = std::sqrt(std::max(0.0, c.trace() / 2.0));
  if (!(v.norm() > 3.0 * rms)) return rms;
  const Eigen::Vector2d g = v.normalized();
  return std::sqrt(std::max(0.0, g.dot(c * g)));
}

/// ToolAxisResult's axis fields (direction, tilt, offset, radius, encoder scale, their sigmas,
/// `covariance`) from the parameters (tilt, a, s) and their 5x5 covariance.
inline void fillAxis(const double* tilt, const double* a, double scale, const Eigen::Matrix<double, 5, 5>& c,
                     ToolAxisResult& result) {
  double e1[3], e2[3], u[3];
  tiltBasis(tilt, e1, e2, u);
  const Eigen::Map<const Eigen::Vector3d> b1(e1), b2(e2), axis(u);
  result.covariance = c;
  result.direction_base = axis;
  result.tilt_deg = std::acos(std::clamp(axis.z(), -1.0, 1.0)) * kDegPerRad;
  result.tilt_sigma_deg = lengthSigma(Eigen::Vector2d(tilt[0], tilt[1]), c.topLeftCorner<2, 2>()) * kDegPerRad;
  result.tilt_azimuth_deg =
      std::hypot(axis.x(), axis.y()) > 0.0 ? std::atan2(axis.y(), axis.x()) * kDegPerRad : 0.0;
  result.offset_mm = -(a[0] * b1 + a[1] * b2);
  result.radius_mm = std::hypot(a[0], a[1]);
  result.radius_sigma_mm = lengthSigma(Eigen::Vector2d(a[0], a[1]), c.block<2, 2>(2, 2));
  result.offset_sigma_mm = std::sqrt(std::max(0.0, c.block<2, 2>(2, 2).trace() / 2.0));
  result.encoder_scale = scale;
  result.encoder_scale_sigma = std::sqrt(std::max(0.0, c(4, 4)));
}

/// The tilt parameters (tx, ty) whose exp([tx, ty, 0]x) e_z is the unit `u` (z > 0).
inline Eigen::Vector2d tiltOf(const Eigen::Vector3d& u) {
  const Eigen::Vector3d n = Eigen::Vector3d::UnitZ().cross(u);
  const double angle = std::atan2(n.norm(), u.z());
  return n.norm() > 0.0 ? Eigen::Vector2d((n.normalized() * angle).head<2>()) : Eigen::Vector2d::Zero();
}

/// ToolAxisResult::covariance's parameters (tilt_x, tilt_y, a_1, a_2, s) back from the result's
/// fields (the tilt whose basis turns e_z into direction_base, a = -offset along that basis), as
/// jets with the derivatives first .. first + 4.
template <int N>
void axisJets(const ToolAxisResult& r, int first, ceres::Jet<double, N>* tilt, ceres::Jet<double, N>* a,
              ceres::Jet<double, N>* scale) {
  const Eigen::Vector2d tv = tiltOf(r.direction_base);
  const double t[2] = {tv.x(), tv.y()};
  double e1[3], e2[3], u[3];
  tiltBasis(t, e1, e2, u);
  const Eigen::Vector3d av = -r.offset_mm;
  tilt[0] = ceres::Jet<double, N>(t[0], first);
  tilt[1] = ceres::Jet<double, N>(t[1], first + 1);
  a[0] = ceres::Jet<double, N>(av.dot(Eigen::Map<const Eigen::Vector3d>(e1)), first + 2);
  a[1] = ceres::Jet<double, N>(av.dot(Eigen::Map<const Eigen::Vector3d>(e2)), first + 3);
  *scale = ceres::Jet<double, N>(r.encoder_scale, first + 4);
}

}  // namespace gantrycal::calib::detail
