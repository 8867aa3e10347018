// Rotation conventions (conventions.h): (E1)-(E4).
#include "gantrycal/calib/conventions.h"

#include <algorithm>
#include <cmath>

namespace gantrycal::calib {

Eigen::Vector3d rpyFromRotation(const Eigen::Matrix3d& r) {
  // (E1) written out:
  //   [ cy cp   cy sp sr - sy cr   cy sp cr + sy sr ]
  //   [ sy cp   sy sp sr + cy cr   sy sp cr - cy sr ]
  //   [ -sp     cp sr              cp cr            ]
  const double cos_pitch = std::hypot(r(0, 0), r(1, 0));
  const double pitch = std::atan2(-r(2, 0), cos_pitch);
  if (cos_pitch > 1e-9) return {std::atan2(r(2, 1), r(2, 2)), pitch, std::atan2(r(1, 0), r(0, 0))};
  // Gimbal lock (sp = +-1): with roll = 0 the second column is (-sy, cy, 0) for either sign.
  return {0.0, pitch, std::atan2(-r(0, 1), r(1, 1))};
}

Eigen::Matrix3d rotationFromRpy(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Quaterniond quaternionFromRotation(const Eigen::Matrix3d& rotation) {
  Eigen::Quaterniond q(rotation);
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1.0;
  return q;
}

Eigen::Vector3d rotationVectorFromRotation(const Eigen::Matrix3d& rotation) {
  // Through the quaternion (w >= 0): angle = 2 atan2(|v|, w) in [0, pi], well conditioned also
  // near 0 and near pi, where the trace formula loses its precision.
  const Eigen::Quaterniond q = quaternionFromRotation(rotation);
  const double s = q.vec().norm();
  if (s < 1e-15) return 2.0 * q.vec();  // angle ~ 2 s: the first-order term
  return 2.0 * std::atan2(s, q.w()) * q.vec() / s;
}

Eigen::Matrix3d rotationFromRotationVector(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  if (angle < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, v / angle).toRotationMatrix();
}

Eigen::Matrix3d pointCovariance(const Eigen::Vector3d& q, const Eigen::Vector3d& translation_sigma_mm,
                                double rotation_sigma_rad) {
  // (E4): d(Rp) = [theta]x Rp = -[Rp]x theta, Cov = [Rp]x S [Rp]x^T with S = s2 I, s2 the
  // per-axis variance (the RMS angle's square shared by three axes).
  const double s2 = rotation_sigma_rad * rotation_sigma_rad / 3.0;
  Eigen::Matrix3d cov = s2 * (q.squaredNorm() * Eigen::Matrix3d::Identity() - q * q.transpose());
  cov.diagonal() += translation_sigma_mm.cwiseAbs2();
  return cov;
}

}  // namespace gantrycal::calib
