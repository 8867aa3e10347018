#pragma once
// Quantiles the solves' tests are stated in (the check gate, the noise priors' test).

namespace gantrycal::calib {

/// The p-quantile of chi-square(dof) by the Wilson-Hilferty approximation (Wilson & Hilferty
/// 1931, "The distribution of chi-square", PNAS 17: (X/k)^(1/3) is nearly normal with mean
/// 1 - 2/(9k) and variance 2/(9k)); within 4 % of the exact quantile for dof >= 3 at p <= 0.9999
/// (slightly above it, so the gate errs towards passing).
double chiSquareQuantile(double p, int dof);

/// The p-quantile of Fisher's F(d1, d2) (0 < p < 1, d1, d2 >= 1; NaN outside): the CDF
/// I_{d1 f / (d1 f + d2)}(d1 / 2, d2 / 2), the regularized incomplete beta function by its
/// continued fraction (Abramowitz & Stegun 26.5.8, evaluated by Lentz's method), inverted by
/// bisection to a relative 1e-10.
double fQuantile(double p, int d1, int d2);

/// The standard normal p-quantile (0 < p < 1; NaN outside), to a double's precision: Acklam's
/// rational approximation refined by one Halley step.
double normalQuantile(double p);

}  // namespace gantrycal::calib
