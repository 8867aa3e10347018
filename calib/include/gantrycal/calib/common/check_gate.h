#pragma once
// The checks' gate: are the checks' errors consistent with the error the solution predicts?
//
// A check is a touched marker never used to solve; its error (predicted - touched base
// position) has, when the calibration is right, the covariance of the prediction plus the
// touch's noise. Per check k and base axis i, with v_ki = predicted_sigma_ki^2 + touch^2,
//
//   e_k = sum_i error_ki^2 / v_ki                          ~ chi-square(3)  (each check),
//
// and, because the checks share the solution's own error (with one contact every check carries
// the same translation error), the checks as a whole are tested in two parts: their common shift
// m = mean_k error_k, and their spread about it,
//
//   C = sum_i m_i^2 / mean_k v_ki                          <= chi-square(3)        in distribution,
//   S = sum_k sum_i (error_ki - m_i)^2 / v_ki              <= chi-square(3 (K-1))  in distribution
//
// (whole variances bound each part's, so both tests err towards passing). The gate fails when C
// or S exceeds its `total_probability` quantile (the checks as a whole are off: the calibration
// is wrong), or when any e_k exceeds the `single_probability` quantile of chi-square(3) (one gross
// error among many checks: a wrong marker index or a bad touch). The thresholds are in units of
// the predicted error, never a fixed mm limit. Pure function, no I/O.
#include "gantrycal/calib/common/statistics.h"

#include <Eigen/Core>

#include <vector>

namespace gantrycal::calib {

/// One check's row: measured (touched) vs predicted base position, in the base frame.
struct CheckResult {
  int check = 0;  ///< index into the problem's checks
  int marker = 0;
  int captures = 0;  ///< 0: its marker is seen in no capture (nothing else is set)
  Eigen::Vector3d measured_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d predicted_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d error_mm = Eigen::Vector3d::Zero();  ///< predicted - measured, per base axis
  double error_norm_mm = 0.0;
  /// 1 sigma per base axis of the prediction (solution uncertainty + the marker's own noise),
  /// and the RMS error expected against a touch (adds the touch's noise).
  Eigen::Vector3d predicted_sigma_mm = Eigen::Vector3d::Zero();
  double expected_error_mm = 0.0;
};

struct CheckGateOptions {
  double contact_sigma_mm = 0.03;      ///< touch noise per axis, mm (the solve's contact noise)
  /// With >= 4 checks, the touch noise is also measured from the checks' own scatter about their
  /// common shift (robustly: the noise t at which the median of their squared deviations over
  /// predicted variance + t^2 is chi-square(1)'s median, so a few wrong checks do not inflate it) and the larger
  /// of the two used, at most `max_touch_factor` x contact_sigma_mm: a prior that is too
  /// optimistic for the cell's touches does not fail good calibrations, and checks that scatter
  /// more than touches do still fail.
  bool measure_touch_noise = true;
  double max_touch_factor = 3.0;
  double total_probability = 0.999;    ///< quantile of chi-square(3K) the sum must stay below
  double single_probability = 0.9999;  ///< quantile of chi-square(3) each check must stay below
};

/// What the gate makes of the checks.
enum class CheckVerdict {
  not_evaluated,    ///< no check whose marker is seen
  pass,             ///< consistent with the predicted error
  few_checks_off,   ///< a few checks far off, the rest consistent: those checks are wrong
  most_checks_off,  ///< the checks as a whole are off: the calibration is wrong
};

const char* checkVerdictName(CheckVerdict verdict);

struct CheckGate {
  CheckVerdict verdict = CheckVerdict::not_evaluated;
  int evaluated = 0;             ///< checks whose marker is seen (K)
  int dof = 0;                   ///< 3 (K - 1), of the spread
  double statistic = 0.0;        ///< S, the checks' spread about their common shift
  double threshold = 0.0;        ///< total_probability quantile of chi-square(dof)
  double common_statistic = 0.0; ///< C, their common shift
  double common_threshold = 0.0; ///< total_probability quantile of chi-square(3)
  double single_threshold = 0.0; ///< single_probability quantile of chi-square(3)
  double touch_sigma_mm = 0.0;   ///< the touch noise the gate used, per axis
  double touch_measured_mm = 0.0;  ///< measured from the checks' scatter (0: not measured)
  /// e_k per row of the checks (0 for a check not evaluated).
  std::vector<double> normalised;
  /// Rows of the checks that were evaluated, largest e_k first.
  std::vector<int> worst;
  /// Rows whose e_k exceeds single_threshold, largest first.
  std::vector<int> off;

  bool pass() const { return verdict == CheckVerdict::pass || verdict == CheckVerdict::not_evaluated; }
};

/// Tests the `checks` rows of a solve against their predicted error.
CheckGate gateChecks(const std::vector<CheckResult>& checks, const CheckGateOptions& options = {});

}  // namespace gantrycal::calib
