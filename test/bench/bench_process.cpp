// Whole-process figures of issues 6 and 17: the `gantrycal` tool as a user runs it (process start,
// every stage, the reports written) against bare PCL programs that load the same captures,
// `gantrycal --version` against the bare PCL program, `gantrycal batch` on N datasets against N
// single runs one after another, and the peak memory of `calibrate` against one capture's
// in-memory size and against the bare PCL program holding one capture.
// N is 20 (the figure); GANTRYCAL_BENCH_BATCH overrides it (the ctest smoke run uses 2).
#define CATCH_CONFIG_ENABLE_BENCHMARKING
#include <catch2/catch.hpp>

#include <gantrycal/filters/capture_loader.h>
#include <gantrycal/pipeline/dataset.h>

#include "bench_figures.h"
#include "bench_support.h"

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <map>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace fs = std::filesystem;
using namespace gantrycal;
using bench::SimulatedSet;
using bench::simulated;

namespace {

struct ProcessRun {
  int exit_code = -1;
  long max_rss_kb = 0;  ///< peak resident set, when measured through gantrycal_peak_rss
};

/// Runs `program` with `args`, output to /dev/null, and waits for it. With `measure_memory` it
/// runs through gantrycal_peak_rss (see peak_rss.cpp for why).
ProcessRun runProgram(const std::string& program, const std::vector<std::string>& args, bool measure_memory = false) {
  const std::string rss_file = (fs::temp_directory_path() / ("gantrycal_bench_rss_" + std::to_string(::getpid()))).string();
  std::vector<std::string> all;
  if (measure_memory) all = {GANTRYCAL_PEAK_RSS, rss_file};
  all.push_back(program);
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  ProcessRun run;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return run;
  int status = 0;
  rusage usage{};
  if (::wait4(pid, &status, 0, &usage) == pid && WIFEXITED(status)) run.exit_code = WEXITSTATUS(status);
  if (measure_memory) {
    std::FILE* in = std::fopen(rss_file.c_str(), "r");
    run.exit_code = -1;
    if (in) {
      if (std::fscanf(in, "%d %ld", &run.exit_code, &run.max_rss_kb) != 2) run.exit_code = -1;
      std::fclose(in);
    }
    std::remove(rss_file.c_str());
  }
  return run;
}

/// The gantrycal tool with `args` (runProgram).
ProcessRun runTool(const std::vector<std::string>& args, bool measure_memory = false) {
  return runProgram(GANTRYCAL_TOOL, args, measure_memory);
}

/// The bare PCL program of issue 17 (bare_pcl_load.cpp) on `capture`.
ProcessRun runBarePcl(const std::string& capture, bool measure_memory = false) {
  return runProgram(GANTRYCAL_BARE_PCL_LOAD, {capture}, measure_memory);
}

/// Capture 0 of the set of this width written again as binary PCD (x y z rgb), as issue 17's
/// start-up and memory budgets name it (made once per width).
const std::string& binaryCapture(int width) {
  static std::map<int, std::string> files;
  auto it = files.find(width);
  if (it != files.end()) return it->second;
  const SimulatedSet& set = simulated().get(width);
  const fs::path out = simulated().root() / ("footprint_" + set.size + "_binary.pcd");
  pcl::PointCloud<pcl::PointXYZRGB> cloud;
  const bool ok = pcl::io::loadPCDFile(set.dataset.captures.at(0).cloud.string(), cloud) == 0 &&
                  pcl::io::savePCDFileBinary(out.string(), cloud) == 0;
  return files[width] = ok ? out.string() : std::string();
}
const std::string& binary1280() { return binaryCapture(1280); }

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

/// Runs per figure of the memory benchmark (median of them): 5; GANTRYCAL_BENCH_RUNS overrides it
/// (the ctest smoke run uses 1).
int memoryRuns() {
  const char* env = std::getenv("GANTRYCAL_BENCH_RUNS");
  const int n = env ? std::atoi(env) : 5;
  return n > 0 ? n : 5;
}

int batchSize() {
  const char* env = std::getenv("GANTRYCAL_BENCH_BATCH");
  const int n = env ? std::atoi(env) : 20;
  return n > 0 ? n : 20;
}

/// N dataset folders that all use the captures of `set` (dataset.yaml files with absolute
/// capture paths; the captures are the same bytes, so every run does the same work).
std::vector<std::string> batchDatasets(const SimulatedSet& set, int n) {
  std::vector<std::string> folders;
  for (int i = 0; i < n; ++i) {
    const fs::path dir = simulated().root() / ("batch_" + set.size) / ("ds" + std::to_string(i));
    fs::create_directories(dir);
    pipeline::saveDataset(set.dataset, dir / "dataset.yaml");
    folders.push_back(dir.string());
  }
  return folders;
}

/// In-memory size of one capture as the pipeline holds it: the organized PointXYZ cloud plus the
/// pixel-aligned image.
double captureBytes(const SimulatedSet& set) {
  filters::CaptureLoadOptions options;
  options.units = set.dataset.cloud_units;
  const filters::Capture c = filters::loadCapture(set.dataset.captures.at(0).cloud, options);
  return static_cast<double>(c.cloud->size() * sizeof(pcl::PointXYZ) + c.image.total() * c.image.elemSize());
}

}  // namespace

TEST_CASE("process: gantrycal calibrate as a user runs it, 3 captures", "[bench][process]") {
  for (const int width : {1280, 2448}) {
    const SimulatedSet& set = simulated().get(width);
    const std::string out = (simulated().root() / ("process_out_" + set.size)).string();
    REQUIRE(runTool({"calibrate", set.dataset.file.string(), "--out", out}).exit_code == 0);
    BENCHMARK("process " + set.size + ": gantrycal calibrate, 3 captures") {
      return runTool({"calibrate", set.dataset.file.string(), "--out", out}).exit_code;
    };
  }
}

TEST_CASE("process: bare PCL programs, one per capture, and start-up", "[bench][process][footprint]") {
  // Issue 17's references, as processes: the bare PCL program (pcl_io's loadPCDFile of one
  // capture, then exit) on each of the 3 captures the calibrate benchmark reads, and on one
  // 1280x1024 binary capture against `gantrycal --version`.
  for (const int width : {1280, 2448}) {
    const SimulatedSet& set = simulated().get(width);
    for (const auto& c : set.dataset.captures) REQUIRE(runBarePcl(c.cloud.string()).exit_code == 0);
    BENCHMARK("process " + set.size + ": 3 x bare PCL program, one capture each") {
      int worst = 0;
      for (const auto& c : set.dataset.captures) worst = std::max(worst, runBarePcl(c.cloud.string()).exit_code);
      return worst;
    };
  }
  REQUIRE_FALSE(binary1280().empty());
  REQUIRE(runTool({"--version"}).exit_code == 0);
  BENCHMARK("startup: gantrycal --version") { return runTool({"--version"}).exit_code; };
  BENCHMARK("startup: bare PCL program, one 1280x1024 binary capture") { return runBarePcl(binary1280()).exit_code; };
}

TEST_CASE("process: gantrycal batch on N datasets vs N single runs", "[bench][batch]") {
  const SimulatedSet& set = simulated().get(1280);
  const int n = batchSize();
  const std::vector<std::string> datasets = batchDatasets(set, n);
  std::vector<std::string> batch_args{"batch"};
  batch_args.insert(batch_args.end(), datasets.begin(), datasets.end());
  batch_args.push_back("--out-root");
  batch_args.push_back((simulated().root() / "batch_out").string());
  REQUIRE(runTool(batch_args).exit_code == 0);
  std::printf("batch: %d datasets of 3 captures at %s\n", n, set.size.c_str());
  BENCHMARK("batch " + set.size + ": N x gantrycal calibrate, one after another") {
    int worst = 0;
    for (int i = 0; i < n; ++i) {
      const std::string out = (simulated().root() / "single_out" / std::to_string(i)).string();
      worst = std::max(worst, runTool({"calibrate", datasets[static_cast<std::size_t>(i)], "--out", out}).exit_code);
    }
    return worst;
  };
  BENCHMARK("batch " + set.size + ": gantrycal batch, N datasets") { return runTool(batch_args).exit_code; };
}

TEST_CASE("process: peak memory of calibrate against one capture's in-memory size", "[bench][memory]") {
  // Issue 17: the peak of a 3-capture 1280x1024 calibrate (default threads) against the peak of
  // the bare PCL program holding one 1280x1024 binary capture, each the median of 5 runs
  // (memoryRuns), alternating; the same at 2448x2048 with 3 and 6 captures, against the bare
  // program holding one 2448x2048 capture, for information (and flatness).
  std::printf("\npeak memory (max RSS of the process, median of %d alternating runs):\n", memoryRuns());
  const SimulatedSet* sets[] = {&simulated().get(1280), &simulated().get(2448), &simulated().sixCaptures()};
  for (const SimulatedSet* set : sets) {
    const int width = set == &simulated().get(1280) ? 1280 : 2448;
    const std::string& reference = binaryCapture(width);
    REQUIRE_FALSE(reference.empty());
    std::vector<double> peaks, bare;
    for (int k = 0; k < memoryRuns(); ++k) {
      const ProcessRun ref = runBarePcl(reference, true);
      REQUIRE(ref.exit_code == 0);
      bare.push_back(ref.max_rss_kb / 1024.0);
      const std::string out = (simulated().root() / ("memory_out_" + set->size)).string();
      const ProcessRun run = runTool({"calibrate", set->dataset.file.string(), "--out", out}, true);
      REQUIRE(run.exit_code == 0);
      peaks.push_back(run.max_rss_kb / 1024.0);
    }
    const double peak = median(peaks), ref = median(bare);
    const std::string what = set->size + ", " + std::to_string(set->dataset.captures.size()) + " captures";
    std::printf("  calibrate %s: %.1f MiB; bare PCL program holding one %s capture: %.1f MiB: %.2f\n",
                what.c_str(), peak, set->size.c_str(), ref, peak / ref);
    char detail[96];
    std::snprintf(detail, sizeof detail, "%.1f MiB / %.1f MiB", peak, ref);
    bench::figures().push_back({"peak RSS of calibrate, " + what + " / bare PCL program holding one " + set->size,
                                peak / ref, detail, width == 1280 ? "<= 1.5" : ""});
  }

  // Issue 6: the same peaks against the in-memory size of one capture (cloud + image), with one
  // thread and with two.
  const ProcessRun idle = runTool({"--help"}, true);
  REQUIRE(idle.exit_code == 0);
  std::printf("  gantrycal --help: %.1f MiB (the libraries alone)\n", idle.max_rss_kb / 1024.0);
  for (const SimulatedSet* set : sets) {
    const double capture_mb = captureBytes(*set) / (1024.0 * 1024.0);
    for (const char* threads : {"1", "2"}) {
      const std::string out = (simulated().root() / ("memory_out_" + set->size)).string();
      const ProcessRun run =
          runTool({"calibrate", set->dataset.file.string(), "--out", out, "--threads", threads}, true);
      REQUIRE(run.exit_code == 0);
      const double peak_mb = run.max_rss_kb / 1024.0;
      std::printf("  %s, %zu captures, --threads %s: peak %.1f MiB, one capture %.1f MiB: ratio %.2f "
                  "(%.2f without the libraries' %.1f MiB)  budget <= 3\n",
                  set->size.c_str(), set->dataset.captures.size(), threads, peak_mb, capture_mb, peak_mb / capture_mb,
                  (peak_mb - idle.max_rss_kb / 1024.0) / capture_mb, idle.max_rss_kb / 1024.0);
      char detail[96];
      std::snprintf(detail, sizeof detail, "%.1f MiB / %.1f MiB", peak_mb, capture_mb);
      bench::figures().push_back({"peak RSS of calibrate, " + set->size + ", " +
                                      std::to_string(set->dataset.captures.size()) + " captures, --threads " +
                                      threads + " / one capture in memory",
                                  peak_mb / capture_mb, detail, "<= 3"});
    }
  }
}
