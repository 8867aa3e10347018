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

namespace {

/// The continued fraction of the incomplete beta function (Abramowitz & Stegun 26.5.8) at x,
/// evaluated by Lentz's method; converges fast for x < (a + 1) / (a + b + 2).
double betaFraction(double a, double b, double x) {
  constexpr double kTiny = 1e-300, kEps = 1e-15;
  auto guard = [](double v) { return std::abs(v) < kTiny ? kTiny : v; };
  double c = 1.0;
  double d = 1.0 / guard(1.0 - (a + b) * x / (a + 1.0));
  double h = d;
  for (int m = 1; m <= 500; ++m) {
    const double m2 = 2.0 * m;
    // The even step d_{2m} = m (b - m) x / ((a + 2m - 1)(a + 2m)), then the odd d_{2m+1}.
    double term = m * (b - m) * x / ((a + m2 - 1.0) * (a + m2));
    d = 1.0 / guard(1.0 + term * d);
    c = guard(1.0 + term / c);
    h *= d * c;
    term = -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1.0));
    d = 1.0 / guard(1.0 + term * d);
    c = guard(1.0 + term / c);
    const double step = d * c;
    h *= step;
    if (std::abs(step - 1.0) < kEps) break;
  }
  return h;
}

/// The regularized incomplete beta function I_x(a, b).
double incompleteBeta(double a, double b, double x) {
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  const double front = std::exp(std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) +
                                b * std::log1p(-x));
  if (x < (a + 1.0) / (a + b + 2.0)) return front * betaFraction(a, b, x) / a;
  return 1.0 - front * betaFraction(b, a, 1.0 - x) / b;  // I_x(a, b) = 1 - I_{1-x}(b, a)
}

}  // namespace

double fQuantile(double p, int d1, int d2) {
  if (!(p > 0.0 && p < 1.0) || d1 < 1 || d2 < 1) return std::nan("");
  const double a = 0.5 * d1, b = 0.5 * d2;
  auto cdf = [&](double f) { return incompleteBeta(a, b, d1 * f / (d1 * f + d2)); };
  double lo = 1e-12, hi = 1.0;
  while (cdf(hi) < p && hi < 1e12) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-10 * hi; ++i) {
    const double mid = std::sqrt(lo * hi) > 0.0 && hi / lo > 4.0 ? std::sqrt(lo * hi) : 0.5 * (lo + hi);
    (cdf(mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double chiSquareQuantile(double p, int dof) {
  if (dof <= 0) return 0.0;
  const double k = dof;
  const double v = 2.0 / (9.0 * k);
  const double c = 1.0 - v + normalQuantile(p) * std::sqrt(v);
  return k * c * c * c;
}

}  // namespace gantrycal::calib
