#pragma once
// Rotation conventions of the systems a calibration goes into (docs/outputs.md, "export"):
// pure functions on Eigen types, so a program of its own can convert a result the way
// `gantrycal export` does.
//
//   Fixed-axis X-Y-Z angles (URDF rpy, FANUC W P R, KUKA C B A):
//     R = Rz(yaw) * Ry(pitch) * Rx(roll)                                              (E1)
//   Quaternion: R = R(q) with q = (w, x, y, z), |q| = 1, w >= 0 chosen.               (E2)
//   Rotation vector (URScript): r = angle * axis, |r| in [0, pi].                      (E3)
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace gantrycal::calib {

/// Angles of (E1), radians: x = roll about base X, y = pitch about Y, z = yaw about Z, with
/// pitch in [-pi/2, pi/2] and roll, yaw in (-pi, pi]. At gimbal lock (|pitch| = pi/2, where only
/// roll - yaw or roll + yaw is defined) roll is 0 and yaw carries the whole turn, so
/// rotationFromRpy(rpyFromRotation(R)) == R everywhere.
Eigen::Vector3d rpyFromRotation(const Eigen::Matrix3d& rotation);

/// R of (E1) from roll, pitch, yaw (radians).
Eigen::Matrix3d rotationFromRpy(const Eigen::Vector3d& rpy);

/// The unit quaternion of `rotation`, sign chosen so that w >= 0 (E2).
Eigen::Quaterniond quaternionFromRotation(const Eigen::Matrix3d& rotation);

/// The rotation vector of `rotation` (E3): axis times angle in radians, angle in [0, pi].
Eigen::Vector3d rotationVectorFromRotation(const Eigen::Matrix3d& rotation);

/// R of a rotation vector (E3).
Eigen::Matrix3d rotationFromRotationVector(const Eigen::Vector3d& rotation_vector);

/// A rigid transform a_T_b: p_a = rotation * p_b + translation_mm.
struct RigidTransform {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation_mm = Eigen::Vector3d::Zero();

  /// b_T_a: p_b = R^T p_a - R^T t.
  RigidTransform inverse() const { return {rotation.transpose(), -(rotation.transpose() * translation_mm)}; }
  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return rotation * p + translation_mm; }
};

/// 1-sigma per axis of the point q = R p + t of a transform whose translation has independent
/// 1-sigma `translation_sigma_mm` per axis and whose rotation has the RMS angle error
/// `rotation_sigma_rad`, taken as isotropic (rotation_sigma_rad^2 / 3 per axis, left
/// perturbation R_true = exp([theta]x) R):
///   Cov(q) = diag(sigma_t^2) + s^2 (|Rp|^2 I - (Rp)(Rp)^T),  s^2 = rotation_sigma_rad^2 / 3  (E4)
/// `rotated_point` is R p. Returns the covariance (mm^2) in the transform's target frame.
Eigen::Matrix3d pointCovariance(const Eigen::Vector3d& rotated_point, const Eigen::Vector3d& translation_sigma_mm,
                                double rotation_sigma_rad);

}  // namespace gantrycal::calib
