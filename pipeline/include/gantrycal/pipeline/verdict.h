#pragma once
// The verdict of a run (docs/outputs.md, "The verdict"): what report.json, report.html, calibrate's
// last line and batch's rows say of a calibration against its checks. report.h includes it.
#include <gantrycal/pipeline/runner.h>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace gantrycal::pipeline {

/// The verdict of a run (docs/outputs.md, "The verdict"): PASS when every check whose marker is
/// seen is within the tolerance, FAIL when one is not or the calibration failed, NOT VERIFIED when
/// a calibration has no check to measure it by (or no tolerance can be derived).
struct Verdict {
  enum class State { pass, fail, not_verified };
  State state = State::not_verified;
  /// The tolerance on each check's |error|, mm: ReportOptions::tolerance_mm, or 3 x the checks'
  /// expected error when that is 0 (0 when neither is known).
  double tolerance_mm = 0.0;
  std::string tolerance_rule;  ///< how tolerance_mm was set, e.g. "--tolerance" or "3 x expected 0.0120 mm"
  std::string reason;          ///< one sentence: why it failed, why it is not verified, or what passed
  int checks_seen = 0;         ///< checks whose marker is seen in a capture
  int checks_outside = 0;      ///< of those, beyond the tolerance
  /// The verdict's scope (a solved run): what the data verified beyond the checks' errors, and
  /// what they did not or cannot (the checks lie on the board's plane, so a mirror through it or
  /// a shift along its normal is invisible to them), one sentence each.
  std::vector<std::string> verified;
  std::vector<std::string> not_verified;
  bool pass() const { return state == State::pass; }
};

/// The tolerance of the default rule: this many times SolveResult::check_expected_mm.
constexpr double kDefaultToleranceFactor = 3.0;

Verdict runVerdict(const CalibrationRun& run);
/// "PASS", "FAIL" or "NOT VERIFIED".
const char* verdictLabel(Verdict::State state);
/// report.json's "verdict": {"pass", "state" (pass|fail|not_verified), "tolerance_mm", "tolerance_rule",
/// "reason", "checks", "checks_outside", "verified", "not_verified"}.
nlohmann::json verdictJson(const Verdict& verdict);
/// A CLI11 check of `--tolerance MM`: empty when `text` is a positive, finite number, otherwise
/// what is wrong with it.
std::string checkToleranceText(const std::string& text);

}  // namespace gantrycal::pipeline
