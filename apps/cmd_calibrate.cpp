// gantrycal calibrate DATASET [--out DIR]: the whole pipeline, then calibration.yaml + reports.
#include "commands.h"

#include <gantrycal/pipeline/refusal.h>
#include <gantrycal/pipeline/config.h>
#include <gantrycal/pipeline/dataset.h>
#include <gantrycal/pipeline/report.h>
#include <gantrycal/pipeline/verdict.h>
#include <gantrycal/pipeline/runner.h>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <iostream>
#include <memory>
#include <optional>

namespace gantrycal::app {
namespace fs = std::filesystem;

namespace {

struct CalibrateArgs {
  std::string dataset;
  std::string out;
  std::string pipeline_file;
  std::vector<std::string> sets;
  bool best_effort = false;
  bool accept_check_failures = false;
  bool json = false;
  int threads = 2;
  std::vector<std::string> exports;
  std::optional<double> tolerance_mm;
};

void printSummary(const pipeline::CalibrationRun& run) {
  for (const auto& c : run.captures) {
    if (!c.ok) continue;
    spdlog::info("capture {:<10} {:>3}/{} markers, {} used, board plane RMS {:.3f} mm, {:.2f} s", c.id,
                 c.markers_found, c.markers_expected, c.markers_valid, c.plane_rms_mm, c.seconds);
  }
  const gantrycal::calib::Calibration* solved = run.calibration();
  if (!solved || !solved->ok()) return;
  const auto& s = *solved;
  const auto& r = s.rotation;
  const auto& t = s.translation_mm;
  const bool fixed_sensor = s.frame == gantrycal::calib::TargetFrame::base;
  spdlog::info("{} ({} = R * p_sensor + t, mm){}:", s.transformName(), fixed_sensor ? "p_base" : "p_tool",
               s.best_effort ? "  ** BEST EFFORT **" : "");
  for (int i = 0; i < 3; ++i) {
    spdlog::info("  [{:12.9f} {:12.9f} {:12.9f}]   [{:10.4f}]", r(i, 0), r(i, 1), r(i, 2), t(i));
  }
  if (s.uncertainty) {
    spdlog::info("uncertainty (1 sigma): rotation {:.4f} deg, translation [{:.4f}, {:.4f}, {:.4f}] mm",
                 s.uncertainty->rotation_deg, s.uncertainty->translation_mm.x(), s.uncertainty->translation_mm.y(),
                 s.uncertainty->translation_mm.z());
  }
  // The three rulers: robot (trusted), sensor, board.
  std::string scales;
  if (run.eye_in_hand && run.eye_in_hand->sensor_scale) {
    const auto& scale = *run.eye_in_hand->sensor_scale;
    scales = fmt::format("sensor vs robot {:.5f} (1 sigma {:.5f}){}", scale.sensor_vs_robot, scale.sigma,
                         s.sensor_correction.applied
                             ? (s.sensor_correction.full ? ", corrected (full stretch)" : ", corrected")
                             : "");
  }
  if (run.eye_to_hand && run.eye_to_hand->scale_measured) {
    scales = fmt::format("sensor vs touches {:.5f} (1 sigma {:.5f})", run.eye_to_hand->sensor_vs_touches,
                         run.eye_to_hand->sensor_vs_touches_sigma);
  }
  if (run.board_pitch) {
    scales += fmt::format("{}board vs declared {:.5f} (1 sigma {:.5f})", scales.empty() ? "" : "; ",
                          run.board_pitch->ratio, run.board_pitch->sigma);
  }
  if (!scales.empty()) spdlog::info("scales: {}", scales);
  int inliers = 0;
  for (const auto& c : s.contacts) inliers += c.inlier ? 1 : 0;
  spdlog::info("contacts: {} of {} agree{}", inliers, s.contacts.size(),
               s.translation_redundant ? ""
               : fixed_sensor          ? " (3 touched markers: a bad touch among them would not be found)"
                                       : " (one contact: the translation has no redundancy)");
  if (!s.checks.empty()) {
    spdlog::info("checks: mean {:.4f} mm, max {:.4f} mm over {} (expected {:.4f} mm)", s.check_mean_mm,
                 s.check_max_mm, s.checks.size(), s.check_expected_mm);
  }
  if (run.after_c && run.c_axis && run.c_axis->ok()) {
    const auto& a = *run.c_axis;
    const Eigen::Vector3d o = run.dataset.robot_axes.toController(a.offset_mm);
    spdlog::info("C axis (the sensor turns with the tool; tool_T_sensor is at C = 0): tilt {:.3f} deg (1 sigma {:.3f}) "
                 "towards {:.0f} deg from base +X; the TCP {:.3f} mm off the axis (1 sigma {:.3f}), at C = 0 [{:.3f}, "
                 "{:.3f}, {:.3f}] mm from it{}; the sensor's origin {:.3f} mm off it; encoder scale {:.5f} (1 sigma "
                 "{:.5f}); captures at {} angles, turns up to {:.0f} deg apart",
                 a.tilt_deg, a.tilt_sigma_deg, a.tilt_azimuth_deg, a.radius_mm, a.radius_sigma_mm, o.x(), o.y(), o.z(),
                 run.dataset.robot_axes.identity() ? "" : " in the controller's axes", run.after_c->sensor_radius_mm,
                 a.encoder_scale, a.encoder_scale_sigma, run.after_c->angles.size(), run.after_c->span_deg);
  } else if (run.c_axis && run.c_axis->ok()) {
    const auto& a = *run.c_axis;
    const Eigen::Vector3d o = run.dataset.robot_axes.toController(a.offset_mm);
    spdlog::info("C axis: tilt {:.3f} deg (1 sigma {:.3f}) towards {:.0f} deg from base +X; the TCP {:.3f} mm off the "
                 "axis (1 sigma {:.3f}), at C = 0 [{:.3f}, {:.3f}, {:.3f}] mm from it{}; encoder scale {:.5f} (1 sigma "
                 "{:.5f}); {} angles over {:.0f} deg",
                 a.tilt_deg, a.tilt_sigma_deg, a.tilt_azimuth_deg, a.radius_mm, a.radius_sigma_mm, o.x(), o.y(), o.z(),
                 run.dataset.robot_axes.identity() ? "" : " in the controller's axes", a.encoder_scale,
                 a.encoder_scale_sigma, a.angles, a.span_deg);
  }
}

int runCalibrate(const CalibrateArgs& args) {
  if (args.json) spdlog::set_level(spdlog::level::err);  // stdout carries the JSON only
  pipeline::Dataset ds;
  pipeline::PipelineConfig config;
  try {
    ds = pipeline::loadDataset(args.dataset);
    if (!args.pipeline_file.empty()) config = pipeline::PipelineConfig::fromFile(args.pipeline_file);
    for (const auto& s : args.sets) config.set(s);
    if (args.best_effort) config.set("solve", "accept_best_effort", "true", "--best-effort");
    if (args.accept_check_failures) {
      config.set("solve", "accept_check_failures", "true", "--accept-check-failures");
    }
    if (args.tolerance_mm) config.report.tolerance_mm = *args.tolerance_mm;
  } catch (const pipeline::ConfigError& e) {
    std::cerr << "error: " << e.what() << "\n" << pipeline::refusalLine("options_invalid") << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n" << pipeline::refusalLine("dataset_invalid") << "\n";
    return kExitBadInput;
  }
  const fs::path out = args.out.empty() ? ds.file.parent_path() / "result" : fs::path(args.out);
  pipeline::RunOptions options;
  options.threads = args.threads;
  options.thumbnails = config.report.html;
  options.thumbnail_width_px = pipeline::kReportPictureWidthPx;
  spdlog::info("gantrycal calibrate {} ({} captures)", ds.file.string(), ds.captures.size());
  pipeline::CalibrationRun result = pipeline::runCalibration(ds, config, options);
  std::vector<pipeline::ExportFormat> exports;
  for (const auto& e : args.exports) exports.push_back(*pipeline::parseExportFormat(e));
  std::vector<std::string> export_notes;
  try {
    export_notes = writeOutputs(result, out, config.report.html, exports);
  } catch (const std::logic_error& e) {
    std::cerr << "internal error (a bug in gantrycal, please report it): " << e.what() << "\n";
    return pipeline::kExitInternal;
  } catch (const std::exception& e) {
    // An unwritable --out is bad input whatever the run found: nothing of it could be kept.
    if (!result.ok) std::cerr << "error: " << result.error << "\n" << pipeline::refusalLine(result.refusal) << "\n";
    std::cerr << "error: " << e.what() << "\n" << pipeline::refusalLine("output_unwritable") << "\n";
    return kExitBadInput;
  }
  if (args.json) {
    std::cout << pipeline::jsonText(pipeline::reportJson(result)) << "\n";
  } else {
    printSummary(result);
    for (const auto& w : result.warnings) spdlog::warn("warning: {}", w);
  }
  if (!result.ok) {
    std::cerr << "error: " << result.error << "\n" << pipeline::refusalLine(result.refusal) << "\n";
    spdlog::info("wrote {}{} (\"ok\": false); calibration.yaml was not written", (out / "report.json").string(),
                 config.report.html ? " and report.html" : "");
    return result.exit_code;
  }
  const pipeline::Verdict verdict = pipeline::runVerdict(result);
  spdlog::info("verdict: {}: {}", pipeline::verdictLabel(verdict.state), verdict.reason);
  for (const auto& item : verdict.verified) spdlog::info("  verified: {}", item);
  for (const auto& item : verdict.not_verified) spdlog::info("  not verified: {}", item);
  for (const auto& note : export_notes) spdlog::warn("note: {}", note);
  spdlog::info("wrote {}", (out / "calibration.yaml").string());
  for (const auto format : exports) {
    // A notation refused (a sensor correction it cannot hold) was named in a note instead.
    if (fs::exists(out / pipeline::exportFileName(format))) {
      spdlog::info("wrote {}", (out / pipeline::exportFileName(format)).string());
    }
  }
  return kExitOk;
}

}  // namespace

int calibrateDataset(const std::string& dataset, const std::string& out) {
  CalibrateArgs args;
  args.dataset = dataset;
  args.out = out;
  return runCalibrate(args);
}

Command addCalibrateCommand(CLI::App& root) {
  auto* cmd = root.add_subcommand(
      "calibrate",
      "Calibrate: find tool_T_sensor from a dataset (captures, robot moves, touched markers), or\n"
      "base_T_sensor for a fixed sensor (mounting: eye_to_hand: captures of the static board, touched markers).\n"
      "Writes DIR/calibration.yaml, DIR/report.json and DIR/report.html, all or nothing; a failed run\n"
      "writes report.json (\"ok\": false, the refusal's code) and report.html (the refusal, what the run saw)\n"
      "and never touches an earlier calibration.yaml. Refusal codes: docs/refusals.md.\n"
      "Exit code 0 calibrated, 1 not possible from this data, 2 bad input, 3 internal error (a bug).\n"
      "Examples:\n"
      "  gantrycal calibrate samples/demo\n"
      "  gantrycal calibrate /data/cell3 --out /data/cell3/2026-12-13\n"
      "  gantrycal calibrate /data/cell3 --set interpolate.method=area_ratio --set solve.method=paper\n"
      "  gantrycal calibrate /data/cell3 --pipeline strict.yaml --json\n"
      "  gantrycal calibrate /data/cell3 --export tf2,urdf,kuka");
  auto args = std::make_shared<CalibrateArgs>();
  cmd->add_option("DATASET", args->dataset, "Dataset folder or its dataset.yaml")->required();
  cmd->add_option("-o,--out", args->out, "Output folder (default: DATASET/result)");
  cmd->add_option("-p,--pipeline", args->pipeline_file, "Pipeline file (format gantrycal-pipeline/1)");
  cmd->add_option("-s,--set", args->sets, "Override one parameter: stage.param=value (repeatable; listed below)");
  cmd->add_flag("--best-effort", args->best_effort,
                "When the contacts disagree, give a best-effort translation (marked as such) instead of failing");
  cmd->add_flag("--accept-check-failures", args->accept_check_failures,
                "When the checks disagree with the result beyond their expected error, write the calibration anyway "
                "(with a warning) instead of failing with exit 1");
  cmd->add_flag("--json", args->json, "Print report.json to standard output instead of the summary");
  cmd->add_option("-j,--threads", args->threads, "Captures processed at once (default 2)")->check(CLI::Range(1, 64));
  cmd->add_option("--export", args->exports,
                  "Also write the calibration in these notations beside calibration.yaml (export-NAME.*), "
                  "comma-separated: " + pipeline::exportFormatList())
      ->delimiter(',')
      ->check(pipeline::checkExportFormat);
  cmd->add_option("--tolerance", args->tolerance_mm,
                  "The verdict's tolerance on every check's error, mm (PASS/FAIL at the top of report.html and in "
                  "report.json; default: 3 x the checks' expected error)")
      ->check(pipeline::checkToleranceText);

  cmd->footer(pipeline::parameterHelp(true));

  auto run = [args]() -> int { return runCalibrate(*args); };
  return {cmd, run};
}

}  // namespace gantrycal::app
