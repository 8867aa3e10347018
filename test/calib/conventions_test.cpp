// Rotation conventions (calib/conventions.h) against values worked out by hand from each
// convention's definition, never by running the same code backwards.
#include <gantrycal/calib/conventions.h>

#include <catch2/catch.hpp>

#include <cmath>

using namespace gantrycal::calib;

namespace {

constexpr double kHalfPi = 1.5707963267948966;
const double kRootHalf = std::sqrt(0.5);

Eigen::Matrix3d rows(double a, double b, double c, double d, double e, double f, double g, double h, double i) {
  Eigen::Matrix3d m;
  m << a, b, c, d, e, f, g, h, i;
  return m;
}

// Single-axis rotations written out: Rx(a) = [1 0 0; 0 c -s; 0 s c] and so on.
Eigen::Matrix3d rx(double a) { return rows(1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a)); }
Eigen::Matrix3d ry(double a) { return rows(std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a)); }
Eigen::Matrix3d rz(double a) { return rows(std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1); }

void checkVector(const Eigen::Vector3d& got, const Eigen::Vector3d& expected, double tol = 1e-12) {
  CAPTURE(got.transpose(), expected.transpose());
  CHECK((got - expected).cwiseAbs().maxCoeff() < tol);
}

void checkQuaternion(const Eigen::Quaterniond& q, double x, double y, double z, double w) {
  CAPTURE(q.x(), q.y(), q.z(), q.w());
  CHECK(std::abs(q.x() - x) < 1e-12);
  CHECK(std::abs(q.y() - y) < 1e-12);
  CHECK(std::abs(q.z() - z) < 1e-12);
  CHECK(std::abs(q.w() - w) < 1e-12);
}

}  // namespace

TEST_CASE("conventions: +-90 deg about each single axis", "[calib][conventions]") {
  // Rx(+90) = [1 0 0; 0 0 -1; 0 1 0]: roll 90, quaternion (sin 45, 0, 0, cos 45), vector (pi/2, 0, 0).
  const Eigen::Matrix3d x90 = rows(1, 0, 0, 0, 0, -1, 0, 1, 0);
  checkVector(rpyFromRotation(x90), {kHalfPi, 0, 0});
  checkQuaternion(quaternionFromRotation(x90), kRootHalf, 0, 0, kRootHalf);
  checkVector(rotationVectorFromRotation(x90), {kHalfPi, 0, 0});
  // Rx(-90) = [1 0 0; 0 0 1; 0 -1 0].
  const Eigen::Matrix3d xm90 = rows(1, 0, 0, 0, 0, 1, 0, -1, 0);
  checkVector(rpyFromRotation(xm90), {-kHalfPi, 0, 0});
  checkQuaternion(quaternionFromRotation(xm90), -kRootHalf, 0, 0, kRootHalf);
  checkVector(rotationVectorFromRotation(xm90), {-kHalfPi, 0, 0});
  // Ry(+90) = [0 0 1; 0 1 0; -1 0 0]: gimbal lock, written as pitch 90 with roll 0 and yaw 0.
  const Eigen::Matrix3d y90 = rows(0, 0, 1, 0, 1, 0, -1, 0, 0);
  checkVector(rpyFromRotation(y90), {0, kHalfPi, 0});
  checkQuaternion(quaternionFromRotation(y90), 0, kRootHalf, 0, kRootHalf);
  checkVector(rotationVectorFromRotation(y90), {0, kHalfPi, 0});
  // Ry(-90) = [0 0 -1; 0 1 0; 1 0 0].
  const Eigen::Matrix3d ym90 = rows(0, 0, -1, 0, 1, 0, 1, 0, 0);
  checkVector(rpyFromRotation(ym90), {0, -kHalfPi, 0});
  checkQuaternion(quaternionFromRotation(ym90), 0, -kRootHalf, 0, kRootHalf);
  // Rz(+90) = [0 -1 0; 1 0 0; 0 0 1], Rz(-90) = [0 1 0; -1 0 0; 0 0 1].
  const Eigen::Matrix3d z90 = rows(0, -1, 0, 1, 0, 0, 0, 0, 1);
  checkVector(rpyFromRotation(z90), {0, 0, kHalfPi});
  checkQuaternion(quaternionFromRotation(z90), 0, 0, kRootHalf, kRootHalf);
  checkVector(rotationVectorFromRotation(z90), {0, 0, kHalfPi});
  const Eigen::Matrix3d zm90 = rows(0, 1, 0, -1, 0, 0, 0, 0, 1);
  checkVector(rpyFromRotation(zm90), {0, 0, -kHalfPi});
  checkQuaternion(quaternionFromRotation(zm90), 0, 0, -kRootHalf, kRootHalf);
  checkVector(rotationVectorFromRotation(zm90), {0, 0, -kHalfPi});
}

TEST_CASE("conventions: a general rotation, roll 10 pitch 20 yaw 30 deg", "[calib][conventions]") {
  const double r = 10 * M_PI / 180, p = 20 * M_PI / 180, y = 30 * M_PI / 180;
  const Eigen::Matrix3d rot = rz(y) * ry(p) * rx(r);  // (E1) from the written-out single-axis matrices
  checkVector(rpyFromRotation(rot), {r, p, y});
  // Quaternion of Rz Ry Rx from the half angles: the product qz * qy * qx multiplied out.
  const double cr = std::cos(r / 2), sr = std::sin(r / 2), cp = std::cos(p / 2), sp = std::sin(p / 2),
               cy = std::cos(y / 2), sy = std::sin(y / 2);
  checkQuaternion(quaternionFromRotation(rot), sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
                  cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy);
  // Rotation vector: angle from the trace, axis from the skew part.
  const double angle = std::acos((rot.trace() - 1) / 2);
  const Eigen::Vector3d axis =
      Eigen::Vector3d(rot(2, 1) - rot(1, 2), rot(0, 2) - rot(2, 0), rot(1, 0) - rot(0, 1)) / (2 * std::sin(angle));
  checkVector(rotationVectorFromRotation(rot), angle * axis, 1e-12);
  CHECK((rotationFromRpy({r, p, y}) - rot).cwiseAbs().maxCoeff() < 1e-15);
  CHECK((rotationFromRotationVector(angle * axis) - rot).cwiseAbs().maxCoeff() < 1e-14);
}

TEST_CASE("conventions: near gimbal lock the angles still rebuild the rotation", "[calib][conventions]") {
  for (const double pitch_deg : {90.0, 90.0 - 1e-7, 90.0 - 1e-3, -90.0, -90.0 + 1e-7, 89.9}) {
    for (const double roll_deg : {0.0, 30.0, -120.0}) {
      const double yaw_deg = 10.0;
      const Eigen::Matrix3d rot =
          rz(yaw_deg * M_PI / 180) * ry(pitch_deg * M_PI / 180) * rx(roll_deg * M_PI / 180);
      const Eigen::Vector3d rpy = rpyFromRotation(rot);
      CAPTURE(pitch_deg, roll_deg, rpy.transpose());
      CHECK((rotationFromRpy(rpy) - rot).cwiseAbs().maxCoeff() < 1e-9);
      CHECK(std::abs(rpy.y() - pitch_deg * M_PI / 180) < 1e-6);
    }
  }
}

TEST_CASE("conventions: 180 deg turns keep their axis", "[calib][conventions]") {
  // 180 deg about (1, 1, 0)/sqrt 2: R = 2 a a^T - I = [0 1 0; 1 0 0; 0 0 -1].
  const Eigen::Matrix3d half_turn = rows(0, 1, 0, 1, 0, 0, 0, 0, -1);
  const Eigen::Vector3d v = rotationVectorFromRotation(half_turn);
  CHECK(std::abs(v.norm() - M_PI) < 1e-12);
  CHECK(std::abs(std::abs(v.x()) - M_PI * kRootHalf) < 1e-12);
  CHECK(std::abs(v.x() - v.y()) < 1e-12);
  CHECK(std::abs(v.z()) < 1e-12);
  const Eigen::Quaterniond q = quaternionFromRotation(half_turn);  // w = 0: either sign is the same turn
  CHECK(std::abs(std::abs(q.x()) - kRootHalf) < 1e-12);
  CHECK(std::abs(q.x() - q.y()) < 1e-12);
  CHECK(std::abs(q.z()) < 1e-12);
  CHECK(std::abs(q.w()) < 1e-12);
  checkVector(rpyFromRotation(rz(M_PI)), {0, 0, M_PI});
}

TEST_CASE("conventions: the covariance of a transformed point", "[calib][conventions]") {
  // q = (0, 0, 400) mm; rotation error 0.01 deg RMS (isotropic, s^2 = sigma^2 / 3 per axis): the
  // rotations about x and y move q by 400 s across, about z not at all; t adds its own.
  const double sigma_rad = 0.01 * M_PI / 180;
  const Eigen::Matrix3d cov = pointCovariance({0, 0, 400}, {0.02, 0.03, 0.04}, sigma_rad);
  const double s2 = sigma_rad * sigma_rad / 3;
  CHECK(cov(0, 0) == Approx(0.02 * 0.02 + 400 * 400 * s2).epsilon(1e-12));
  CHECK(cov(1, 1) == Approx(0.03 * 0.03 + 400 * 400 * s2).epsilon(1e-12));
  CHECK(cov(2, 2) == Approx(0.04 * 0.04).epsilon(1e-12));
  CHECK(std::abs(cov(0, 1)) < 1e-15);
  // Inverse of a rigid transform.
  const RigidTransform t{rz(kHalfPi), {10, -20, 300.5}};
  checkVector(t.inverse().translation_mm, {20, 10, -300.5});
  checkVector(t.inverse().apply(t.apply({1, 2, 3})), {1, 2, 3}, 1e-12);
}
