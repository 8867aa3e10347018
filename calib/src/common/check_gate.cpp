#include "gantrycal/calib/common/check_gate.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace gantrycal::calib {

const char* checkVerdictName(CheckVerdict verdict) {
  switch (verdict) {
    case CheckVerdict::not_evaluated: return "not_evaluated";
    case CheckVerdict::pass: return "pass";
    case CheckVerdict::few_checks_off: return "few_checks_off";
    case CheckVerdict::most_checks_off: return "most_checks_off";
  }
  return "unknown";
}

namespace {

/// The two parts of a set of checks' errors: their common shift (the mean error, which carries
/// the solution's own error shared by every check, e.g. the translation's) and their spread about
/// it. Each is normalised by the check's whole predicted variance, an upper bound of its part.
struct Parts {
  double spread = 0.0;  ///< sum_k sum_i (error_ki - mean_i)^2 / var_ki, ~ chi2(3 (K - 1)) at most
  double common = 0.0;  ///< sum_i mean_i^2 / mean_k var_ki, ~ chi2(3) at most
};

Parts parts(const std::vector<CheckResult>& checks, const std::vector<int>& rows, double touch_sq) {
  Parts p;
  if (rows.empty()) return p;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero(), var_mean = Eigen::Vector3d::Zero();
  for (const int k : rows) {
    const CheckResult& c = checks[static_cast<std::size_t>(k)];
    mean += c.error_mm;
    var_mean += c.predicted_sigma_mm.cwiseAbs2() + Eigen::Vector3d::Constant(touch_sq);
  }
  mean /= static_cast<double>(rows.size());
  var_mean /= static_cast<double>(rows.size());
  auto ratio = [](double x2, double var) {
    return var > 0.0 ? x2 / var : (x2 == 0.0 ? 0.0 : std::numeric_limits<double>::infinity());
  };
  for (int i = 0; i < 3; ++i) p.common += ratio(mean(i) * mean(i), var_mean(i));
  for (const int k : rows) {
    const CheckResult& c = checks[static_cast<std::size_t>(k)];
    for (int i = 0; i < 3; ++i) {
      const double d = c.error_mm(i) - mean(i);
      p.spread += ratio(d * d, c.predicted_sigma_mm(i) * c.predicted_sigma_mm(i) + touch_sq);
    }
  }
  return p;
}

bool partsPass(const Parts& p, int count, double probability) {
  return p.common <= chiSquareQuantile(probability, 3) &&
         (count < 2 || p.spread <= chiSquareQuantile(probability, 3 * (count - 1)));
}

/// Per axis, the median of the evaluated checks' errors (zero with fewer than 3).
Eigen::Vector3d medianShift(const std::vector<CheckResult>& checks) {
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  for (int i = 0; i < 3; ++i) {
    std::vector<double> e;
    for (const CheckResult& c : checks) {
      if (c.captures > 0) e.push_back(c.error_mm(i));
    }
    if (e.size() < 3) return Eigen::Vector3d::Zero();
    std::nth_element(e.begin(), e.begin() + static_cast<std::ptrdiff_t>(e.size() / 2), e.end());
    shift(i) = e[e.size() / 2];
  }
  return shift;
}

/// The touch noise per axis from the checks' scatter about their median shift: the t with
///
///   median over checks k and axes i of d_ki^2 / (predicted_sigma_ki^2 + t^2) = 0.4549,
///
/// the median of chi-square(1) (each deviation d_ki is then normal with its whole variance), found
/// by bisection (the left side falls as t grows); 0 when the predicted variances alone already
/// explain the scatter. Subtracting the predicted variance from each d^2 before taking the median
/// instead would understate t^2 by about 1.2 predicted variances (the median of a chi-square(1)
/// draw scaled by v is 0.4549 v, not v), and a gate that takes touches as less noisy than they are
/// names good checks as wrong.
double measuredTouchNoise(const std::vector<CheckResult>& checks) {
  constexpr double kMedianChiSquare1 = 0.4549364;
  std::vector<double> d2, p2;  // squared deviations and predicted variances, per check and axis
  for (int i = 0; i < 3; ++i) {
    std::vector<double> e;
    for (const CheckResult& c : checks) {
      if (c.captures > 0) e.push_back(c.error_mm(i));
    }
    if (e.size() < 4) return 0.0;
    std::nth_element(e.begin(), e.begin() + static_cast<std::ptrdiff_t>(e.size() / 2), e.end());
    const double median = e[e.size() / 2];
    for (const CheckResult& c : checks) {
      if (c.captures == 0) continue;
      const double d = c.error_mm(i) - median;
      d2.push_back(d * d);
      p2.push_back(c.predicted_sigma_mm(i) * c.predicted_sigma_mm(i));
    }
  }
  auto medianRatio = [&](double t2) {
    std::vector<double> r(d2.size());
    for (std::size_t j = 0; j < d2.size(); ++j) {
      const double v = p2[j] + t2;
      r[j] = v > 0.0 ? d2[j] / v : (d2[j] == 0.0 ? 0.0 : std::numeric_limits<double>::infinity());
    }
    std::nth_element(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2), r.end());
    return r[r.size() / 2];
  };
  if (medianRatio(0.0) <= kMedianChiSquare1) return 0.0;
  // At t^2 = median(d^2) / 0.4549 every ratio is at most d^2 / t^2, so their median is at most 0.4549.
  std::vector<double> sorted = d2;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
  double lo = 0.0, hi = sorted[sorted.size() / 2] / kMedianChiSquare1;
  for (int it = 0; it < 60 && hi - lo > 1e-12 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (medianRatio(mid) > kMedianChiSquare1 ? lo : hi) = mid;
  }
  return std::sqrt(0.5 * (lo + hi));
}

}  // namespace

CheckGate gateChecks(const std::vector<CheckResult>& checks, const CheckGateOptions& options) {
  CheckGate gate;
  gate.normalised.assign(checks.size(), 0.0);
  double touch = options.contact_sigma_mm;
  if (options.measure_touch_noise) {
    gate.touch_measured_mm = measuredTouchNoise(checks);
    touch = std::max(touch, std::min(gate.touch_measured_mm, options.max_touch_factor * options.contact_sigma_mm));
  }
  gate.touch_sigma_mm = touch;
  const double touch_sq = touch * touch;
  // Each check is tested about the checks' median shift (with >= 3): the shift they share (the
  // solution's own error, e.g. one contact's) is the common test's, so one unlucky contact does
  // not make every check look wrong, while a check on the wrong marker stands out.
  const Eigen::Vector3d shift = medianShift(checks);
  for (std::size_t k = 0; k < checks.size(); ++k) {
    const CheckResult& c = checks[k];
    if (c.captures == 0) continue;
    double e = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double var = c.predicted_sigma_mm(i) * c.predicted_sigma_mm(i) + touch_sq;
      const double d = c.error_mm(i) - shift(i);
      // A zero variance (no noise at all) makes any error infinitely unlikely.
      e += var > 0.0 ? d * d / var : (d == 0.0 ? 0.0 : std::numeric_limits<double>::infinity());
    }
    gate.normalised[k] = e;
    gate.worst.push_back(static_cast<int>(k));
    ++gate.evaluated;
  }
  if (gate.evaluated == 0) return gate;
  std::stable_sort(gate.worst.begin(), gate.worst.end(), [&](int a, int b) {
    return gate.normalised[static_cast<std::size_t>(a)] > gate.normalised[static_cast<std::size_t>(b)];
  });
  const Parts all = parts(checks, gate.worst, touch_sq);
  gate.statistic = all.spread;
  gate.dof = 3 * (gate.evaluated - 1);
  gate.threshold = chiSquareQuantile(options.total_probability, gate.dof);
  gate.common_statistic = all.common;
  gate.common_threshold = chiSquareQuantile(options.total_probability, 3);
  gate.single_threshold = chiSquareQuantile(options.single_probability, 3);
  for (const int k : gate.worst) {
    if (!(gate.normalised[static_cast<std::size_t>(k)] > gate.single_threshold)) break;
    gate.off.push_back(k);
  }
  if (gate.off.empty() && partsPass(all, gate.evaluated, options.total_probability)) {
    gate.verdict = CheckVerdict::pass;
    return gate;
  }
  // A few checks far off while the others are consistent: those checks are wrong, not the
  // calibration. Otherwise the checks as a whole disagree with it.
  const std::vector<int> rest(gate.worst.begin() + static_cast<std::ptrdiff_t>(gate.off.size()), gate.worst.end());
  const bool few = !gate.off.empty() && 2 * gate.off.size() <= static_cast<std::size_t>(gate.evaluated);
  const bool rest_consistent =
      !rest.empty() && partsPass(parts(checks, rest, touch_sq), static_cast<int>(rest.size()), options.total_probability);
  gate.verdict = few && rest_consistent ? CheckVerdict::few_checks_off : CheckVerdict::most_checks_off;
  return gate;
}

}  // namespace gantrycal::calib
