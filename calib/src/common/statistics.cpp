#include "gantrycal/calib/common/statistics.h"

#include <cmath>
#include <limits>

namespace gantrycal::calib {

double normalQuantile(double p) {
  if (!(p > 0.0 && p < 1.0)) return std::numeric_limits<double>::quiet_NaN();
  // The upper half by symmetry: 1 - p is exact for p >= 0.5 (Sterbenz), and the lower tail keeps
  // the refinement's residual Phi(x) - p free of cancellation.
  if (p > 0.5) return -normalQuantile(1.0 - p);
  // Acklam's rational approximation of the inverse normal CDF (P. J. Acklam, "An algorithm for
  // computing the inverse normal cumulative distribution function", 2003; relative error below
  // 1.15e-9): a central form for p >= 0.02425, a tail form in q = sqrt(-2 ln p) below it.
  constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                          1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                          6.680131188771972e+01,  -1.328068155288572e+01};
  constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                          -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                          3.754408661907416e+00};
  double x;
  if (p < 0.02425) {
    const double q = std::sqrt(-2.0 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  } else {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
  }
  // One Halley step on Phi(x) - p with Phi(x) = erfc(-x / sqrt 2) / 2 (Acklam's refinement): the
  // cubic convergence takes 1e-9 to a double's precision. Skipped where exp(x^2 / 2) overflows
  // (p below about 1e-308, subnormal), which keeps the approximation's 1e-9.
  constexpr double kSqrt2Pi = 2.5066282746310002;
  const double e = 0.5 * std::erfc(-x / std::sqrt(2.0)) - p;
  const double u = e * kSqrt2Pi * std::exp(0.5 * x * x);
  if (std::isfinite(u)) x -= u / (1.0 + 0.5 * x * u);
  return x;
}

double chiSquareQuantile(double p, int dof) {
  if (dof <= 0) return 0.0;
  const double k = dof;
  const double v = 2.0 / (9.0 * k);
  const double c = 1.0 - v + normalQuantile(p) * std::sqrt(v);
  return k * c * c * c;
}

}  // namespace gantrycal::calib
