#pragma once
// Quantiles the solves' tests are stated in (the check gate, the noise priors' test).

namespace gantrycal::calib {

/// The p-quantile of chi-square(dof) by the Wilson-Hilferty approximation (Wilson & Hilferty
/// 1931, "The distribution of chi-square", PNAS 17: (X/k)^(1/3) is nearly normal with mean
/// 1 - 2/(9k) and variance 2/(9k)); within 4 % of the exact quantile for dof >= 3 at p <= 0.9999
/// (slightly above it, so the gate errs towards passing).
double chiSquareQuantile(double p, int dof);

/// The standard normal p-quantile (0 < p < 1; NaN outside), to a double's precision: Acklam's
/// rational approximation refined by one Halley step.
double normalQuantile(double p);

}  // namespace gantrycal::calib
