// Whole-process figures of issue 6: the `gantrycal` tool as a user runs it (process start, every
// stage, the reports written), `gantrycal batch` on N datasets against N single runs one after
// another, and the peak memory of `calibrate` against the in-memory size of one capture.
// N is 20 (the figure); GANTRYCAL_BENCH_BATCH overrides it (the ctest smoke run uses 2).
#define CATCH_CONFIG_ENABLE_BENCHMARKING
#include <catch2/catch.hpp>

#include <gantrycal/filters/capture_loader.h>
#include <gantrycal/pipeline/dataset.h>

#include "bench_support.h"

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

/// Runs the gantrycal tool with `args`, output to /dev/null, and waits for it. With
/// `measure_memory` it runs through gantrycal_peak_rss (see peak_rss.cpp for why).
ProcessRun runTool(const std::vector<std::string>& args, bool measure_memory = false) {
  const std::string rss_file = (fs::temp_directory_path() / ("gantrycal_bench_rss_" + std::to_string(::getpid()))).string();
  std::vector<std::string> all;
  if (measure_memory) all = {GANTRYCAL_PEAK_RSS, rss_file};
  all.push_back(GANTRYCAL_TOOL);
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
  // The tool's footprint before any capture: its libraries (PCL, VTK, OpenCV, Ceres) mapped in.
  const ProcessRun idle = runTool({"--help"}, true);
  REQUIRE(idle.exit_code == 0);
  std::printf("\npeak memory (max RSS of the process; one capture = PointXYZ cloud + image as held):\n");
  std::printf("  gantrycal --help: %.1f MB (the libraries alone: PCL, VTK, OpenCV, GDAL, Ceres, ...)\n",
              idle.max_rss_kb / 1024.0);
  const SimulatedSet* sets[] = {&simulated().get(1280), &simulated().get(2448), &simulated().sixCaptures()};
  for (const SimulatedSet* set : sets) {
    const double capture_mb = captureBytes(*set) / (1024.0 * 1024.0);
    for (const char* threads : {"1", "2"}) {
      const std::string out = (simulated().root() / ("memory_out_" + set->size)).string();
      const ProcessRun run =
          runTool({"calibrate", set->dataset.file.string(), "--out", out, "--threads", threads}, true);
      REQUIRE(run.exit_code == 0);
      const double peak_mb = run.max_rss_kb / 1024.0;
      std::printf("  %s, %zu captures, --threads %s: peak %.1f MB, one capture %.1f MB: ratio %.2f "
                  "(%.2f without the libraries' %.1f MB)  budget <= 3\n",
                  set->size.c_str(), set->dataset.captures.size(), threads, peak_mb, capture_mb, peak_mb / capture_mb,
                  (peak_mb - idle.max_rss_kb / 1024.0) / capture_mb, idle.max_rss_kb / 1024.0);
    }
  }
}
