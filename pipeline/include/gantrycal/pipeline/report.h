#pragma once
// Report writers: calibration.yaml, report.json and report.html (docs/outputs.md).
#include <gantrycal/pipeline/export.h>
#include <gantrycal/pipeline/runner.h>

// report.json is handed out as nlohmann::json: a dependency of this header, which the installed
// package declares (gantrycalConfig.cmake: find_dependency(nlohmann_json), linked to gantrycal::pipeline).
#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

namespace gantrycal::pipeline {

/// calibration.yaml (format gantrycal-calibration/1) of a successful run.
std::string calibrationYaml(const CalibrationRun& run);

/// report.json (format gantrycal-report/1): everything the run found, ok or not.
nlohmann::json reportJson(const CalibrationRun& run);

/// The captures array of report.json (also written by `inspect`).
nlohmann::json capturesJson(const Dataset& dataset, const std::vector<CaptureResult>& captures,
                            const std::optional<calib::SolveResult>& solve);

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
  bool pass() const { return state == State::pass; }
};

/// The width of the annotated pictures report.html shows (RunOptions::thumbnail_width_px for
/// calibrate and batch): marker indices readable, a 3-capture page of 1280 x 1024 captures < 3 MB.
constexpr int kReportPictureWidthPx = 1024;

/// The tolerance of the default rule: this many times SolveResult::check_expected_mm.
constexpr double kDefaultToleranceFactor = 3.0;

Verdict runVerdict(const CalibrationRun& run);
/// "PASS", "FAIL" or "NOT VERIFIED".
const char* verdictLabel(Verdict::State state);
/// report.json's "verdict": {"pass", "state" (pass|fail|not_verified), "tolerance_mm", "tolerance_rule",
/// "reason", "checks", "checks_outside"}.
nlohmann::json verdictJson(const Verdict& verdict);
/// A CLI11 check of `--tolerance MM`: empty when `text` is a positive, finite number, otherwise
/// what is wrong with it.
std::string checkToleranceText(const std::string& text);

/// report.html: self-contained (inline SVG figures, CSS, JPEG pictures as data: URIs; no script),
/// opens offline; the verdict at the top. Its figures carry fixed ids (docs/outputs.md).
std::string reportHtml(const CalibrationRun& run);

/// Writes the outputs of `run` into `out_dir` (created when missing), all or nothing:
/// on success calibration.yaml, report.json (and report.html when `html`); on failure only
/// report.json with "ok": false — an earlier calibration.yaml is left untouched. Throws
/// std::runtime_error naming the folder when it cannot be written. `exports`: the calibration in
/// these notations too, beside calibration.yaml (exportFileName(), export.h), made from the
/// calibration.yaml text itself; returns what they cannot carry (ExportResult::notes).
std::vector<std::string> writeOutputs(const CalibrationRun& run, const std::filesystem::path& out_dir, bool html,
                                      const std::vector<ExportFormat>& exports = {});

/// `j` as JSON text (indented by `indent`, or on one line with -1). Bytes that are not UTF-8 (a
/// path or a PCD header in another encoding) are written as U+FFFD instead of failing, so
/// report.json is always written.
std::string jsonText(const nlohmann::json& j, int indent = 2);

/// Escapes text for HTML.
std::string htmlEscape(const std::string& text);

}  // namespace gantrycal::pipeline
