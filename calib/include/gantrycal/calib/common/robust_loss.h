#pragma once
// Robust losses for iteratively reweighted least squares, on residual norms in units of sigma.
namespace gantrycal::calib {

enum class RobustLoss {
  none,   ///< plain least squares
  huber,  ///< rho(z) = z^2/2 for z <= c, c z - c^2/2 beyond: weight c / z
  tukey,  ///< Tukey's biweight: weight (1 - (z/c)^2)^2 for z < c, 0 beyond (redescending)
};

const char* robustLossName(RobustLoss loss);

/// The default threshold c of each loss on a 3D residual norm, in sigma: Huber 3 (2.9 % of
/// Gaussian residuals are down-weighted at all), Tukey 6 (a weight of 0.5 at 3.2 sigma; below
/// that, Tukey would discard ordinary 3D residuals), none 0.
double defaultLossThreshold(RobustLoss loss);

/// IRLS weight w(z) = rho'(z) / z for a residual norm z >= 0 and threshold c > 0, both in sigma.
double robustWeight(RobustLoss loss, double z, double c);

}  // namespace gantrycal::calib
