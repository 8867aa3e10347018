#include "gantrycal/calib/common/noise.h"

#include "gantrycal/calib/common/statistics.h"

#include "common/text.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace gantrycal::calib {

double noiseFromResiduals(const std::vector<double>& r2, const std::vector<double>& v, int dof) {
  if (dof <= 0 || r2.empty() || r2.size() != v.size()) return 0.0;
  auto chi = [&](double s2) {
    double sum = 0.0;
    for (std::size_t i = 0; i < r2.size(); ++i) {
      const double var = s2 + v[i];
      sum += var > 0.0 ? r2[i] / var : (r2[i] > 0.0 ? std::numeric_limits<double>::infinity() : 0.0);
    }
    return sum;
  };
  const double n = static_cast<double>(dof);
  if (!(chi(0.0) > n)) return 0.0;
  // At s^2 = sum r2 / dof every term is at most r2_i / s^2, so the sum is at most dof.
  double lo = 0.0, hi = 0.0;
  for (const double x : r2) hi += x;
  hi /= n;
  if (!std::isfinite(hi)) return hi;
  for (int it = 0; it < 100 && hi - lo > 1e-12 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (chi(mid) > n ? lo : hi) = mid;
  }
  return std::sqrt(0.5 * (lo + hi));
}

NoiseLevel noiseLevel(double prior_mm, double measured_mm, int dof, int min_dof) {
  NoiseLevel l;
  l.prior_mm = prior_mm;
  l.dof = dof;
  l.measured_mm = dof > 0 ? measured_mm : 0.0;
  if (dof < min_dof || dof <= 0) {
    l.used_mm = l.estimate_mm = prior_mm;
    return l;
  }
  l.estimate_mm = std::max(prior_mm, measured_mm);
  // One-sided test of H0 "sigma = prior": nu s^2 / prior^2 ~ chi-square(nu) under H0 (noise.h).
  const double statistic = prior_mm > 0.0 ? dof * measured_mm * measured_mm / (prior_mm * prior_mm) : INFINITY;
  l.prior_statistic = statistic;
  l.prior_rejected = dof > 2 && statistic > chiSquareQuantile(kPriorTestProbability, dof);
  // Rejected: s with Student's allowance, E[t(nu)^2] = nu / (nu - 2); otherwise as before.
  l.used_mm = l.prior_rejected ? measured_mm * std::sqrt(dof / (dof - 2.0)) : l.estimate_mm;
  return l;
}

std::string fewDofWarning(const NoiseLevel& level, const std::string& what, const std::string& fix) {
  if (!level.prior_rejected || level.dof >= kFewNoiseDof ||
      !(level.prior_statistic > chiSquareQuantile(kPriorWarnProbability, level.dof))) {
    return {};
  }
  // sigma / s lies below sqrt(nu / q_0.05(nu)) with 95 %; the level used already carries
  // sqrt(nu / (nu - 2)) of it, so the stated 1 sigma may still be small by the ratio.
  const double small = std::sqrt((level.dof - 2.0) / chiSquareQuantile(1.0 - kPriorTestProbability, level.dof));
  using detail::num;
  return what + " was measured from only " + std::to_string(level.dof) + " degrees of freedom and is above its prior (" +
         num(level.measured_mm) + " vs " + num(level.prior_mm) + " mm): the stated 1 sigma uses " +
         num(level.used_mm) + " mm (Student's allowance for so few) and may still be up to about " + num(small, 1) +
         "x small; " + fix;
}


}  // namespace gantrycal::calib
