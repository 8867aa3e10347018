#pragma once
// What the sensor saw and what was touched: the observations every solve takes (eye in hand,
// eye to hand). All lengths are millimetres.
#include <Eigen/Core>

#include <cstddef>
#include <string>
#include <vector>

namespace gantrycal::calib {

/// One marker as seen in one capture.
struct MarkerObservation {
  int capture = 0;  ///< index into HandEyeProblem::robot_mm
  int marker = 0;   ///< marker id (the pipeline maps grid [row, col] to row * cols + col)
  Eigen::Vector3d sensor_mm = Eigen::Vector3d::Zero();  ///< sensor_p: position in the sensor frame
  /// Relative inverse variance: this observation's noise is sensor_sigma_mm / sqrt(weight).
  double weight = 1.0;
};

/// A marker touched with the TCP: the TCP position in base while touching it.
struct TouchedMarker {
  int marker = 0;
  Eigen::Vector3d base_mm = Eigen::Vector3d::Zero();
};

/// Touch k's variance beyond the touch's own noise, per axis (mm^2): the mean of the diagonal of
/// `covariance_mm2[k]` (a correction applied to its position, e.g. a rotary C axis's offset at the
/// angle it was touched at; the solves weigh a touch by one variance per axis); 0 when the list
/// is empty or shorter.
inline double extraTouchVariance(const std::vector<Eigen::Matrix3d>& covariance_mm2, std::size_t k) {
  return k < covariance_mm2.size() ? covariance_mm2[k].trace() / 3.0 : 0.0;
}

/// Empty when `covariance_mm2` (a problem's check_covariance_mm2 or contact_covariance_mm2, named
/// `what`) is empty or holds one finite matrix with a diagonal >= 0 per touch of `touches`;
/// otherwise what is wrong (the solves refuse it as invalid input).
inline std::string touchCovarianceProblem(const std::vector<Eigen::Matrix3d>& covariance_mm2, std::size_t touches,
                                          const std::string& what) {
  if (covariance_mm2.empty()) return {};
  if (covariance_mm2.size() != touches) {
    return what + " holds " + std::to_string(covariance_mm2.size()) + " matrices for " + std::to_string(touches) +
           " touches (one per touch, or none)";
  }
  for (std::size_t k = 0; k < touches; ++k) {
    if (!covariance_mm2[k].allFinite() || (covariance_mm2[k].diagonal().array() < 0.0).any()) {
      return what + "[" + std::to_string(k) + "] is not a covariance (not finite, or a variance below 0)";
    }
  }
  return {};
}

}  // namespace gantrycal::calib
