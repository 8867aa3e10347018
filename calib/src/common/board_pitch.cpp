#include "gantrycal/calib/common/board_pitch.h"

#include <Eigen/Eigenvalues>

#include <cmath>

namespace gantrycal::calib {

BoardPitch measureBoardPitch(const std::vector<std::vector<BoardMarkerPosition>>& captures,
                             const Eigen::Matrix3d& correction) {
  BoardPitch pitch;
  std::vector<double> ratios, formal;
  double row_sum = 0.0, col_sum = 0.0, row_w = 0.0, col_w = 0.0, rms_sum = 0.0;
  for (const auto& markers : captures) {
    std::vector<BoardMarkerPosition> used;
    for (const auto& m : markers) {
      if (m.board_mm.allFinite() && m.sensor_mm.allFinite()) used.push_back({m.board_mm, correction * m.sensor_mm});
    }
    if (used.size() < 4) continue;
    Eigen::Vector2d x_mean = Eigen::Vector2d::Zero();
    Eigen::Vector3d p_mean = Eigen::Vector3d::Zero();
    for (const auto& m : used) {
      x_mean += m.board_mm;
      p_mean += m.sensor_mm;
    }
    x_mean /= static_cast<double>(used.size());
    p_mean /= static_cast<double>(used.size());
    Eigen::Matrix2d xtx = Eigen::Matrix2d::Zero();
    Eigen::Matrix<double, 3, 2> ptx = Eigen::Matrix<double, 3, 2>::Zero();
    for (const auto& m : used) {
      const Eigen::Vector2d x = m.board_mm - x_mean;
      xtx += x * x.transpose();
      ptx += (m.sensor_mm - p_mean) * x.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(xtx);
    if (!(eig.eigenvalues()(1) > 0.0) || eig.eigenvalues()(0) < 1e-4 * eig.eigenvalues()(1)) continue;
    const Eigen::Matrix<double, 3, 2> ab = ptx * xtx.inverse();
    if (!ab.allFinite()) continue;
    double ss = 0.0;
    for (const auto& m : used) ss += (m.sensor_mm - p_mean - ab * (m.board_mm - x_mean)).squaredNorm();
    const double dof = 3.0 * static_cast<double>(used.size()) - 9.0;
    const double rms = dof > 0.0 ? std::sqrt(ss / dof) : 0.0;  // per axis
    const double wa = xtx(0, 0), wb = xtx(1, 1);
    const double na = ab.col(0).norm(), nb = ab.col(1).norm();
    ratios.push_back((na * wa + nb * wb) / (wa + wb));
    rms_sum += rms;
    formal.push_back(rms / std::sqrt(wa + wb));
    row_sum += na * wa;
    row_w += wa;
    col_sum += nb * wb;
    col_w += wb;
    pitch.markers += static_cast<int>(used.size());
  }
  const int n = static_cast<int>(ratios.size());
  if (n == 0) return pitch;
  pitch.measured = true;
  pitch.captures = n;
  double mean = 0.0, formal_mean = 0.0;
  for (int i = 0; i < n; ++i) {
    mean += ratios[static_cast<std::size_t>(i)];
    formal_mean += formal[static_cast<std::size_t>(i)];
  }
  mean /= n;
  formal_mean /= n;
  double scatter = 0.0;
  if (n >= 2) {
    for (const double r : ratios) scatter += (r - mean) * (r - mean);
    scatter = std::sqrt(scatter / (n - 1));
  }
  pitch.ratio = mean;
  pitch.sigma = std::max(formal_mean, scatter) / std::sqrt(static_cast<double>(n));
  pitch.residual_rms_mm = rms_sum / n;
  pitch.along_rows = row_sum / row_w;
  pitch.along_columns = col_sum / col_w;
  return pitch;
}

}  // namespace gantrycal::calib
