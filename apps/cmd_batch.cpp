// gantrycal batch DATASET...: many calibrations in parallel, one summary, JSON lines and JUnit XML.
#include "commands.h"

#include <gantrycal/pipeline/file_io.h>
#include <gantrycal/pipeline/junit.h>
#include <gantrycal/pipeline/regression.h>
#include <gantrycal/pipeline/report.h>
#include <gantrycal/pipeline/verdict.h>
#include <gantrycal/pipeline/runner.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

namespace gantrycal::app {
namespace fs = std::filesystem;

namespace {

struct BatchArgs {
  std::vector<std::string> datasets;
  std::string out_root;
  std::string jsonl;
  std::string junit;
  std::vector<std::string> sets;
  int jobs = 2;
  std::optional<double> tolerance_mm;
  std::string shard;  ///< "K/N", empty for every dataset
};

struct BatchRow {
  std::string dataset;
  int exit_code = kExitBadInput;
  std::string error;
  std::string refusal;  ///< the failed run's stable code (docs/refusals.md)
  double seconds = 0;
  double check_mean_mm = 0, check_max_mm = 0;
  std::size_t checks = 0;
  bool best_effort = false;
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  std::string transform;  ///< whose translation t is: tool_T_sensor, or base_T_sensor (eye_to_hand)
  std::string out;
  std::optional<pipeline::Verdict> verdict;  ///< when the dataset was calibrated (or its run failed)
  nlohmann::json c_axis;  ///< report.json's c_axis, null without a C axis

  /// A failed row: the run failed, or its verdict is FAIL (a check beyond the tolerance).
  bool failed() const {
    return exit_code != kExitOk || (verdict && verdict->state == pipeline::Verdict::State::fail);
  }
  bool notVerified() const {
    return !failed() && verdict && verdict->state == pipeline::Verdict::State::not_verified;
  }
  /// What the table and JUnit say of a failed row.
  std::string failure() const {
    return exit_code != kExitOk ? "error: " + error + " [code: " + refusal + "]" : "FAIL: " + verdict->reason;
  }
};


/// Calibrates dataset i of the batch and writes its outputs; never throws for bad data (the row
/// holds the exit code and the error).
BatchRow runDataset(const BatchArgs& a, const pipeline::PipelineConfig& config, std::size_t i) {
  BatchRow row;
  row.dataset = a.datasets[i];
  const auto t0 = std::chrono::steady_clock::now();
  try {
    const pipeline::Dataset ds = pipeline::loadDataset(a.datasets[i]);
    pipeline::RunOptions options;
    options.threads = 1;  // the datasets run in parallel instead
    options.thumbnails = config.report.html;
    options.thumbnail_width_px = pipeline::kReportPictureWidthPx;
    const auto result = pipeline::runCalibration(ds, config, options);
    const fs::path out = a.out_root.empty()
                             ? ds.file.parent_path() / "result"
                             : fs::path(a.out_root) / fmt::format("{:03d}_{}", i, ds.file.parent_path().filename().string());
    pipeline::writeOutputs(result, out, config.report.html);
    row.out = out.string();
    row.exit_code = result.exit_code;
    row.error = result.error;
    row.refusal = result.refusal;
    row.verdict = pipeline::runVerdict(result);
    row.c_axis = pipeline::cAxisReportJson(result);
    if (result.ok) {
      const gantrycal::calib::Calibration& c = *result.calibration();
      row.check_mean_mm = c.check_mean_mm;
      row.check_max_mm = c.check_max_mm;
      row.checks = c.checks.size();
      row.best_effort = c.best_effort;
      row.t = c.translation_mm;
      row.transform = c.transformName();
    }
  } catch (const std::logic_error& e) {  // a broken invariant of gantrycal, not the dataset's fault
    row.exit_code = pipeline::kExitInternal;
    row.error = std::string("internal error (a bug in gantrycal, please report it): ") + e.what();
    row.refusal = "internal_error";
  } catch (const std::exception& e) {
    row.exit_code = kExitBadInput;
    row.error = e.what();
    row.refusal = "dataset_invalid";
  }
  row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return row;
}

/// Progress after `finished` of n datasets: one overwritten line on a terminal, a log line
/// otherwise.
void printProgress(const BatchRow& row, std::size_t finished, std::size_t n, bool tty) {
  if (tty) {
    std::fprintf(stderr, "\r[%zu/%zu] %-60.60s", finished, n, row.dataset.c_str());
    if (finished == n) std::fprintf(stderr, "\r%80s\r", "");
    std::fflush(stderr);
  } else {
    spdlog::info("[{}/{}] {} {}", finished, n, row.failed() ? "FAIL" : "ok  ", row.dataset);
  }
}

/// Runs the datasets of the batch at positions `selected` of a.datasets on a.jobs threads; the
/// rows are in the order of `selected`.
std::vector<BatchRow> runDatasets(const BatchArgs& a, const pipeline::PipelineConfig& config,
                                  const std::vector<std::size_t>& selected) {
  const std::size_t n = selected.size();
  std::vector<BatchRow> rows(n);
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex print_mutex;
  const bool tty = ::isatty(::fileno(stderr)) != 0;
  auto worker = [&]() {
    for (std::size_t i = next++; i < n; i = next++) {
      rows[i] = runDataset(a, config, selected[i]);
      const std::size_t finished = ++done;
      std::lock_guard<std::mutex> lock(print_mutex);
      printProgress(rows[i], finished, n, tty);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::min<int>(a.jobs, static_cast<int>(n)); ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  return rows;
}

/// Prints the summary table; returns the number of failed datasets.
int printSummary(const std::vector<BatchRow>& rows, double wall) {
  int failed = 0;
  spdlog::info("{:<40} {:>4} {:<12} {:>10} {:>10} {:>10} {:>8}  {}", "dataset", "exit", "verdict", "check mean",
               "check max", "tolerance", "seconds", "");
  for (const auto& r : rows) {
    failed += r.failed() ? 1 : 0;
    const bool tolerance = r.verdict && r.verdict->tolerance_mm > 0;
    spdlog::info("{:<40} {:>4} {:<12} {:>10} {:>10} {:>10} {:>8.2f}  {}", r.dataset, r.exit_code,
                 r.verdict ? pipeline::verdictLabel(r.verdict->state) : "FAIL",
                 r.checks ? fmt::format("{:.4f}", r.check_mean_mm) : "-",
                 r.checks ? fmt::format("{:.4f}", r.check_max_mm) : "-",
                 tolerance ? fmt::format("{:.4f}", r.verdict->tolerance_mm) : "-", r.seconds,
                 r.failed() ? r.failure() : r.notVerified() ? r.verdict->reason : (r.best_effort ? "best effort" : ""));
  }
  spdlog::info("{} passed, {} failed ({:.2f} s wall)", rows.size() - static_cast<std::size_t>(failed), failed, wall);
  return failed;
}

/// One JSON line per dataset (--jsonl).
std::string jsonLines(const std::vector<BatchRow>& rows) {
  std::string lines;
  for (const auto& r : rows) {
    nlohmann::json j = {{"dataset", r.dataset}, {"ok", r.exit_code == kExitOk}, {"exit_code", r.exit_code},
                        {"seconds", r.seconds}, {"out", r.out}};
    if (r.verdict) j["verdict"] = pipeline::verdictJson(*r.verdict);
    if (!r.c_axis.is_null()) j["c_axis"] = r.c_axis;
    if (r.exit_code == kExitOk) {
      j["transform"] = r.transform;
      j["translation"] = {r.t.x(), r.t.y(), r.t.z()};
      j["check_mean_mm"] = r.check_mean_mm;
      j["check_max_mm"] = r.check_max_mm;
      j["best_effort"] = r.best_effort;
    } else {
      j["error"] = r.error;
      j["refusal"] = r.refusal;
    }
    lines += pipeline::jsonText(j, -1) + "\n";
  }
  return lines;
}

/// The JUnit XML report, one test case per dataset (--junit), named as the dataset was given.
/// A dataset whose verdict is NOT VERIFIED (no checks) is a skipped test case: it calibrated, but
/// nothing measured it.
std::string junitXml(const std::vector<BatchRow>& rows, double wall) {
  std::vector<pipeline::JunitCase> cases;
  for (const auto& r : rows) {
    pipeline::JunitCase c;
    c.name = r.dataset;
    c.seconds = r.seconds;
    if (r.failed()) {
      c.failure_message = r.exit_code != kExitOk ? r.error : r.verdict->reason;
      c.failure_text = r.exit_code != kExitOk
                           ? fmt::format("exit code {}{}", r.exit_code, r.refusal.empty() ? "" : ", code: " + r.refusal)
                           : std::string("verdict FAIL");
    } else if (r.notVerified()) {
      c.skipped_message = r.verdict->reason;
    }
    cases.push_back(std::move(c));
  }
  return pipeline::junitXml("gantrycal batch", "gantrycal.calibrate", cases, wall);
}

/// gantrycal batch: the exit code is the largest of the datasets' (kExitBadInput for a bad --set
/// or an output file that cannot be written).
int runBatch(const BatchArgs& a) {
  pipeline::PipelineConfig config;
  try {
    for (const auto& s : a.sets) config.set(s);
    if (a.tolerance_mm) config.report.tolerance_mm = *a.tolerance_mm;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
  // A shard keeps each dataset's position in the whole list, so --out-root names its folders as
  // the unsharded run does and the shards' JSON lines concatenate into the whole batch's.
  std::vector<std::size_t> selected(a.datasets.size());
  for (std::size_t i = 0; i < selected.size(); ++i) selected[i] = i;
  if (!a.shard.empty()) {
    const auto shard = pipeline::parseShard(a.shard);  // checked when parsed
    std::vector<std::string> keys;
    for (const auto& d : a.datasets) keys.push_back(pipeline::shardKey(d));
    selected = pipeline::shardSelection(keys, *shard);
    spdlog::info("shard {}/{}: {} of {} datasets", shard->index, shard->count, selected.size(), a.datasets.size());
  }
  const auto t_start = std::chrono::steady_clock::now();
  const std::vector<BatchRow> rows = runDatasets(a, config, selected);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

  printSummary(rows, wall);
  int worst = kExitOk;
  for (const auto& r : rows) {
    // A dataset that calibrated but failed its verdict: the data did not give a calibration within tolerance.
    worst = std::max(worst, r.failed() && r.exit_code == kExitOk ? kExitNotPossible : r.exit_code);
  }

  try {
    if (!a.jsonl.empty()) pipeline::writeFileAtomically(a.jsonl, jsonLines(rows));
    if (!a.junit.empty()) pipeline::writeFileAtomically(a.junit, junitXml(rows, wall));
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
  return worst;
}

}  // namespace

Command addBatchCommand(CLI::App& root) {
  auto* cmd = root.add_subcommand(
      "batch",
      "Calibrate many datasets, in parallel, and print one summary table. Keeps going past a failing\n"
      "dataset and exits non-zero at the end if any failed (the largest exit code; 1 for a dataset that\n"
      "calibrated but whose verdict is FAIL: a check beyond --tolerance). Each dataset's\n"
      "outputs go to DATASET/result, or to OUT_ROOT/<n>_<name> with --out-root.\n"
      "Examples:\n"
      "  gantrycal batch /data/cells/*/ --jsonl runs.jsonl --junit junit.xml\n"
      "  gantrycal batch samples/demo /data/cells/*/ --out-root /tmp/batch\n"
      "  gantrycal batch /data/cells/*/ --shard 3/8 --jsonl runs-3.jsonl   # one machine's eighth\n"
      "With --shard K/N only a share of the datasets runs: the paths are sorted and every N-th from\n"
      "the K-th on is taken, whatever order they are listed in; the N shards' JSON lines together are\n"
      "the whole batch's (docs/large-runs.md).");
  auto a = std::make_shared<BatchArgs>();
  cmd->add_option("DATASET", a->datasets, "Dataset folders or dataset.yaml files")->required();
  cmd->add_option("--out-root", a->out_root, "Write each dataset's outputs below this folder");
  cmd->add_option("--jsonl", a->jsonl, "Write one JSON line per dataset to this file");
  cmd->add_option("--junit", a->junit, "Write a JUnit XML report (one test case per dataset) to this file");
  cmd->add_option("-s,--set", a->sets, "Override one parameter for every dataset: stage.param=value (listed below)");
  cmd->add_option("-j,--jobs", a->jobs, "Datasets calibrated at once (default 2)")->check(CLI::Range(1, 64));
  cmd->add_option("--tolerance", a->tolerance_mm,
                  "The verdict's tolerance on every check's error, mm, for every dataset (default: 3 x each "
                  "dataset's expected check error); a FAIL verdict is a failed row")
      ->check(pipeline::checkToleranceText);
  cmd->add_option("--shard", a->shard,
                  "Run only shard K of N of the datasets (K from 1): for CI matrices, Slurm arrays, GNU parallel")
      ->check(pipeline::checkShardText);

  cmd->footer(pipeline::parameterHelp());

  auto run = [a]() -> int { return runBatch(*a); };
  return {cmd, run};
}

}  // namespace gantrycal::app
