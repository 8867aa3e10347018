#pragma once
// Internal: the small rotation algebra the solvers share -- the cross-product matrix and the
// orthogonal Procrustes solution -- written once.
#include <Eigen/Core>
#include <Eigen/SVD>

#include <limits>

namespace gantrycal::calib::detail {

/// [v]x, the matrix with [v]x w = v x w.
inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

/// The rotation R maximising trace(R^T H) for a cross-covariance H = sum w b a^T (so R a ~ b),
/// with what the solvers judge it by: H = U S V^T, R = U D V^T with D = diag(1, 1, det(U V^T))
/// (Umeyama 1991, eq. (39)-(40)); the reflection guard keeps R proper when the best orthogonal
/// matrix would be a reflection, so rank 2 is enough.
struct Procrustes {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  double largest = 0.0;  ///< S's first singular value
  double second = 0.0;   ///< S's second
  double trace_ds = 0.0;  ///< trace(D S): Umeyama's (42) numerator of the scale
};

/// A non-finite H gives NaN throughout (Eigen's SVD leaves its results unset for it).
inline Procrustes procrustes(const Eigen::Matrix3d& h) {
  Procrustes p;
  if (!h.allFinite()) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    p.rotation.setConstant(nan);
    p.largest = p.second = p.trace_ds = nan;
    return p;
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d signs = Eigen::Vector3d::Ones();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0) signs(2) = -1.0;
  p.rotation = svd.matrixU() * signs.asDiagonal() * svd.matrixV().transpose();
  const Eigen::Vector3d& s = svd.singularValues();
  p.largest = s(0);
  p.second = s(1);
  p.trace_ds = s.dot(signs);
  return p;
}

}  // namespace gantrycal::calib::detail
