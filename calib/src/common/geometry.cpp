// Rigid fits and point-spread measures the solves share (common/geometry.h).
#include "gantrycal/calib/common/geometry.h"

#include "common/procrustes.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>

namespace gantrycal::calib {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

RigidFit fitRigidWeighted(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to,
                          const std::vector<double>& weights) {
  // Umeyama (1991), eq. (39)-(41) without scale: the weighted centroids, the cross-covariance
  // H = sum w (to - to~)(from - from~)^T = U S V^T, R = U diag(1, 1, det(U V^T)) V^T.
  RigidFit out;
  double wsum = 0.0;
  Eigen::Vector3d cf = Eigen::Vector3d::Zero(), ct = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < from.size(); ++i) {
    wsum += weights[i];
    cf += weights[i] * from[i];
    ct += weights[i] * to[i];
  }
  if (!(wsum > 0.0)) return out;
  cf /= wsum;
  ct /= wsum;
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < from.size(); ++i) h += weights[i] * (to[i] - ct) * (from[i] - cf).transpose();
  out.R = detail::procrustes(h).rotation;
  out.t = ct - out.R * cf;
  return out;
}

double spreadCondition(const std::vector<Eigen::Vector3d>& points) {
  if (points.size() < 2) return kInf;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : points) c += p;
  c /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) cov += (p - c) * (p - c).transpose();
  const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvalues();  // ascending
  const double s1 = std::sqrt(std::max(0.0, ev(2))), s2 = std::sqrt(std::max(0.0, ev(1)));
  if (!(s1 > 0.0) || !(s2 > 1e-9 * s1)) return kInf;
  return s1 / s2;
}

std::vector<std::size_t> farthestPointOrder(const std::vector<Eigen::Vector3d>& points, std::size_t count) {
  std::vector<std::size_t> chosen;
  double far = 0.0;
  std::size_t fa = 0, fb = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (std::size_t j = i + 1; j < points.size(); ++j) {
      if ((points[i] - points[j]).norm() > far) {
        far = (points[i] - points[j]).norm();
        fa = i;
        fb = j;
      }
    }
  }
  if (!(far > 0.0) || count == 0) return chosen;
  chosen = {fa, fb};
  chosen.resize(std::min<std::size_t>(2, count));
  while (chosen.size() < std::min(count, points.size())) {
    std::size_t best = 0;
    double best_d = -1.0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      double d = kInf;
      for (const std::size_t c : chosen) d = std::min(d, (points[i] - points[c]).norm());
      if (d > best_d) {
        best_d = d;
        best = i;
      }
    }
    if (!(best_d > 0.0)) break;
    chosen.push_back(best);
  }
  return chosen;
}

}  // namespace gantrycal::calib
