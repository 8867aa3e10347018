#include "gantrycal/calib/common/board_consistency.h"
#include "gantrycal/calib/angles.h"

#include "common/text.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace gantrycal::calib {
namespace {

/// Angle between two directions, deg; atan2 of |a x b| and a . b stays accurate near 0 and 180
/// deg, where acos of the dot product loses half the digits.
double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * kDegPerRad;
}

/// The right-handed orthonormal frame [a, b', a x b'] of two board axes (b' = b made orthogonal
/// to a, Gram-Schmidt).
Eigen::Matrix3d boardFrame(const Eigen::Vector3d& along_row, const Eigen::Vector3d& along_column) {
  const Eigen::Vector3d a = along_row.normalized();
  const Eigen::Vector3d b = (along_column - along_column.dot(a) * a).normalized();
  Eigen::Matrix3d f;
  f << a, b, a.cross(b);
  return f;
}

/// Angle of the rotation f_to * f_from^T, deg (from its trace and its skew part: accurate at
/// both ends of 0..180).
double rotationDeg(const Eigen::Matrix3d& f_from, const Eigen::Matrix3d& f_to) {
  const Eigen::Matrix3d r = f_to * f_from.transpose();
  const double c = (r.trace() - 1.0) / 2.0;
  const double s = 0.5 * Eigen::Vector3d(r(2, 1) - r(1, 2), r(0, 2) - r(2, 0), r(1, 0) - r(0, 1)).norm();
  return std::atan2(s, c) * kDegPerRad;
}

}  // namespace

BoardAxes fitBoardAxes(const std::vector<BoardMarkerPosition>& markers) {
  BoardAxes axes;
  std::vector<const BoardMarkerPosition*> used;
  for (const auto& m : markers) {
    if (m.board_mm.allFinite() && m.sensor_mm.allFinite()) used.push_back(&m);
  }
  axes.markers = static_cast<int>(used.size());
  // (1) has 3 unknown vectors (o, a, b): 3 markers not on one line determine them.
  if (used.size() < 3) {
    axes.reason = "only " + std::to_string(used.size()) + " markers measured, at least 3 not on one line needed";
    return axes;
  }
  Eigen::Vector2d x_mean = Eigen::Vector2d::Zero();
  Eigen::Vector3d p_mean = Eigen::Vector3d::Zero();
  for (const auto* m : used) {
    x_mean += m->board_mm;
    p_mean += m->sensor_mm;
  }
  x_mean /= static_cast<double>(used.size());
  p_mean /= static_cast<double>(used.size());
  Eigen::Matrix2d xtx = Eigen::Matrix2d::Zero();
  Eigen::Matrix<double, 3, 2> ptx = Eigen::Matrix<double, 3, 2>::Zero();
  for (const auto* m : used) {
    const Eigen::Vector2d x = m->board_mm - x_mean;
    xtx += x * x.transpose();
    ptx += (m->sensor_mm - p_mean) * x.transpose();
  }
  // Markers on (nearly) one line leave the axis across it undetermined: the spread across must
  // be at least 1 % of the spread along (eigenvalues are squared spreads, hence 1e-4).
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(xtx);
  const Eigen::Vector2d spread = eig.eigenvalues();  // ascending
  if (!(spread(1) > 0.0) || spread(0) < 1e-4 * spread(1)) {
    axes.reason = "the " + std::to_string(used.size()) + " measured markers lie on one line of the board";
    return axes;
  }
  const Eigen::Matrix<double, 3, 2> ab = ptx * xtx.inverse();
  const double na = ab.col(0).norm(), nb = ab.col(1).norm();
  if (!(na > 0.0) || !(nb > 0.0) || !ab.allFinite()) {
    axes.reason = "the markers' sensor positions do not spread along the board";
    return axes;
  }
  axes.along_row = ab.col(0) / na;
  axes.along_column = ab.col(1) / nb;
  double ss = 0.0;
  for (const auto* m : used) {
    const Eigen::Vector3d model = p_mean + ab * (m->board_mm - x_mean);
    ss += (m->sensor_mm - model).squaredNorm();
  }
  axes.rms_mm = std::sqrt(ss / static_cast<double>(used.size()));
  axes.ok = true;
  return axes;
}

std::string describe(BoardTurn turn, double rotation_deg) {
  switch (turn) {
    case BoardTurn::same: return "oriented the same way";
    case BoardTurn::turned_180: return "turned 180 deg";
    case BoardTurn::turned: return "turned by " + detail::num(rotation_deg, 0) + " deg";
    case BoardTurn::mirrored_left_right: return "mirrored left-right";
    case BoardTurn::mirrored_top_bottom: return "mirrored top-bottom";
    case BoardTurn::mirrored: return "mirrored left-right and turned by " + detail::num(rotation_deg, 0) + " deg";
  }
  return "changed";
}

BoardAxesComparison compareBoardAxes(const BoardAxes& reference, const BoardAxes& other, double max_angle_deg) {
  BoardAxesComparison out;
  out.row_angle_deg = angleDeg(reference.along_row, other.along_row);
  out.column_angle_deg = angleDeg(reference.along_column, other.along_column);
  const Eigen::Matrix3d f_ref = boardFrame(reference.along_row, reference.along_column);
  // (1): under pure translation both axes are the same in every capture.
  if (out.row_angle_deg <= max_angle_deg && out.column_angle_deg <= max_angle_deg) {
    out.rotation_deg = rotationDeg(f_ref, boardFrame(other.along_row, other.along_column));
    return out;
  }
  // A turn keeps the grid's handedness (the normal a x b); a mirror reverses it.
  const bool mirrored = reference.along_row.cross(reference.along_column).dot(other.along_row.cross(other.along_column)) < 0.0;
  if (!mirrored) {
    out.rotation_deg = rotationDeg(f_ref, boardFrame(other.along_row, other.along_column));
    out.turn = out.rotation_deg >= 180.0 - max_angle_deg ? BoardTurn::turned_180 : BoardTurn::turned;
    return out;
  }
  out.rotation_deg = rotationDeg(f_ref, boardFrame(-other.along_row, other.along_column));
  if (out.row_angle_deg >= 180.0 - max_angle_deg && out.column_angle_deg <= max_angle_deg) {
    out.turn = BoardTurn::mirrored_left_right;
  } else if (out.column_angle_deg >= 180.0 - max_angle_deg && out.row_angle_deg <= max_angle_deg) {
    out.turn = BoardTurn::mirrored_top_bottom;
  } else {
    out.turn = BoardTurn::mirrored;
  }
  return out;
}

}  // namespace gantrycal::calib
