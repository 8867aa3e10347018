#pragma once
// Report writers: calibration.yaml, report.json and report.html (docs/outputs.md); the verdict
// they carry is in verdict.h.
#include <gantrycal/pipeline/export.h>
#include <gantrycal/pipeline/runner.h>
#include <gantrycal/pipeline/verdict.h>  // report.json and report.html carry the verdict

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

/// report.json's c_axis (docs/outputs.md) of a dataset with a C axis, ok or not (also in
/// `batch --jsonl`); null when the run has none.
nlohmann::json cAxisReportJson(const CalibrationRun& run);

/// The captures array of report.json (also written by `inspect`).
nlohmann::json capturesJson(const Dataset& dataset, const std::vector<CaptureResult>& captures,
                            const std::optional<calib::SolveResult>& solve);

/// The width of the annotated pictures report.html shows (RunOptions::thumbnail_width_px for
/// calibrate and batch): marker indices readable, a 3-capture page of 1280 x 1024 captures < 3 MB.
constexpr int kReportPictureWidthPx = 1024;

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
