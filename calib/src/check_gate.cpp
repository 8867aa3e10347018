#include "gantrycal/calib/check_gate.h"
#include "gantrycal/calib/hand_eye.h"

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

namespace {

/// The two parts of a set of checks' errors: their common shift (the mean error, which carries
/// the solution's own error shared by every check, e.g. the translation's) and their spread about
/// it. Each is normalised by the check's whole predicted variance, an upper bound of its part.
struct Parts {
  double spread = 0.0;  ///< sum_k sum_i (error_ki - mean_i)^2 / var_ki, ~ chi2(3 (K - 1)) at most
  double common = 0.0;  ///< sum_i mean_i^2 / mean_k var_ki, ~ chi2(3) at most
};

Parts parts(const SolveResult& result, const std::vector<int>& rows, double touch_sq) {
  Parts p;
  if (rows.empty()) return p;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero(), var_mean = Eigen::Vector3d::Zero();
  for (const int k : rows) {
    const CheckResult& c = result.checks[static_cast<std::size_t>(k)];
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
    const CheckResult& c = result.checks[static_cast<std::size_t>(k)];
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
Eigen::Vector3d medianShift(const SolveResult& result) {
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  for (int i = 0; i < 3; ++i) {
    std::vector<double> e;
    for (const CheckResult& c : result.checks) {
      if (c.captures > 0) e.push_back(c.error_mm(i));
    }
    if (e.size() < 3) return Eigen::Vector3d::Zero();
    std::nth_element(e.begin(), e.begin() + static_cast<std::ptrdiff_t>(e.size() / 2), e.end());
    shift(i) = e[e.size() / 2];
  }
  return shift;
}

/// The touch noise per axis from the checks' scatter about their median shift: the median of
/// the squared deviations over that of chi-square(1) (0.4549), less the predicted part.
double measuredTouchNoise(const SolveResult& result) {
  std::vector<int> rows;
  for (std::size_t k = 0; k < result.checks.size(); ++k) {
    if (result.checks[k].captures > 0) rows.push_back(static_cast<int>(k));
  }
  if (rows.size() < 4) return 0.0;
  std::vector<double> excess;
  for (int i = 0; i < 3; ++i) {
    std::vector<double> e;
    for (const int k : rows) e.push_back(result.checks[static_cast<std::size_t>(k)].error_mm(i));
    std::nth_element(e.begin(), e.begin() + static_cast<std::ptrdiff_t>(e.size() / 2), e.end());
    const double median = e[e.size() / 2];
    for (const int k : rows) {
      const CheckResult& c = result.checks[static_cast<std::size_t>(k)];
      const double d = c.error_mm(i) - median;
      excess.push_back(d * d - c.predicted_sigma_mm(i) * c.predicted_sigma_mm(i));
    }
  }
  std::nth_element(excess.begin(), excess.begin() + static_cast<std::ptrdiff_t>(excess.size() / 2), excess.end());
  const double var = excess[excess.size() / 2] / 0.4549;
  return var > 0.0 ? std::sqrt(var) : 0.0;
}

}  // namespace

CheckGate gateChecks(const SolveResult& result, const CheckGateOptions& options) {
  CheckGate gate;
  gate.normalised.assign(result.checks.size(), 0.0);
  double touch = options.contact_sigma_mm;
  if (options.measure_touch_noise) {
    gate.touch_measured_mm = measuredTouchNoise(result);
    touch = std::max(touch, std::min(gate.touch_measured_mm, options.max_touch_factor * options.contact_sigma_mm));
  }
  gate.touch_sigma_mm = touch;
  const double touch_sq = touch * touch;
  // Each check is tested about the checks' median shift (with >= 3): the shift they share (the
  // solution's own error, e.g. one contact's) is the common test's, so one unlucky contact does
  // not make every check look wrong, while a check on the wrong marker stands out.
  const Eigen::Vector3d shift = medianShift(result);
  for (std::size_t k = 0; k < result.checks.size(); ++k) {
    const CheckResult& c = result.checks[k];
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
  const Parts all = parts(result, gate.worst, touch_sq);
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
      !rest.empty() && partsPass(parts(result, rest, touch_sq), static_cast<int>(rest.size()), options.total_probability);
  gate.verdict = few && rest_consistent ? CheckVerdict::few_checks_off : CheckVerdict::most_checks_off;
  return gate;
}

}  // namespace gantrycal::calib
