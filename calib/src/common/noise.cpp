#include "gantrycal/calib/common/noise.h"

#include "gantrycal/calib/common/statistics.h"

#include "common/text.h"

#include <algorithm>
#include <cmath>

namespace gantrycal::calib {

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
