#pragma once
// Geometry the solves share: the weighted rigid fit of two point sets and how spread a set of
// points is. Pure functions on Eigen types.
#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace gantrycal::calib {

/// Weighted absolute orientation: R, t minimising sum_i w_i |R from_i + t - to_i|^2 (Umeyama
/// 1991 without scale; a proper rotation). Needs >= 3 points not on one line for a unique R.
struct RigidFit {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};
RigidFit fitRigidWeighted(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to,
                          const std::vector<double>& weights);

/// Condition number s1 / s2 of the centred points' two largest singular values (infinite for
/// fewer than 2 distinct points or points on one line).
double spreadCondition(const std::vector<Eigen::Vector3d>& points);

/// Up to `count` indices into `points` spread as far apart as they go (farthest-point order: the
/// two farthest apart first, then each time the one farthest from all chosen; ties to the lower
/// index). Empty when fewer than two distinct points; stops early when every point left
/// coincides with a chosen one.
std::vector<std::size_t> farthestPointOrder(const std::vector<Eigen::Vector3d>& points, std::size_t count);

}  // namespace gantrycal::calib
