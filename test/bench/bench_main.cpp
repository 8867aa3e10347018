// gantrycal_bench's main: Catch2 v2 with benchmarking enabled, plus a listener that keeps every
// benchmark's time and prints, at the end of the run, the ratios the performance budgets of
// issues 6, 13 and 17 are stated in (docs/benchmarks.md), all from this one run.
#define CATCH_CONFIG_MAIN
#define CATCH_CONFIG_ENABLE_BENCHMARKING
#include <catch2/catch.hpp>

#include "bench_figures.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <string>

namespace {

struct Timing {
  double mean_ns = 0.0;
  double min_ns = 0.0;
};

class BudgetListener : public Catch::TestEventListenerBase {
 public:
  using Catch::TestEventListenerBase::TestEventListenerBase;

  void benchmarkEnded(Catch::BenchmarkStats<> const& stats) override {
    Timing t;
    t.mean_ns = stats.mean.point.count();
    t.min_ns = t.mean_ns;
    for (const auto& s : stats.samples) t.min_ns = std::min(t.min_ns, s.count());
    timings_[stats.info.name] = t;
  }

  void testRunEnded(Catch::TestRunStats const&) override {
    if (timings_.empty()) return;
    std::printf("\n=== gantrycal_bench: ratios of this run (mean; min of samples in brackets) ===\n");
    ratio("loader / bare PCL load, 1280x1024", "load 1280x1024: gantrycal::filters::loadCapture",
          "load 1280x1024: pcl::io::loadPCDFile<PointXYZRGB>", 1.0, "<= 1.1");
    ratio("loader / bare PCL load, 2448x2048", "load 2448x2048: gantrycal::filters::loadCapture",
          "load 2448x2048: pcl::io::loadPCDFile<PointXYZRGB>", 1.0, "<= 1.1");
    ratio("per-capture stages now / before issue 24, 1280x1024",
          "stages 1280x1024: now (segments as hints, plane from the markers)",
          "stages 1280x1024: before issue 24 (nearest plane as the board)", 1.0, "<= 1 (issue 24)");
    ratio("per-capture stages now / before issue 24, 2448x2048",
          "stages 2448x2048: now (segments as hints, plane from the markers)",
          "stages 2448x2048: before issue 24 (nearest plane as the board)", 1.0, "(<= 1)");
    ratio("read bytes / bare PCL load, 1280x1024", "load 1280x1024: read the file's bytes",
          "load 1280x1024: pcl::io::loadPCDFile<PointXYZRGB>", 1.0, "(floor)");
    ratio("read bytes / bare PCL load, 2448x2048", "load 2448x2048: read the file's bytes",
          "load 2448x2048: pcl::io::loadPCDFile<PointXYZRGB>", 1.0, "(floor)");
    ratio("calibrate 3 captures / 3 x bare PCL load, 1280x1024", "pipeline 1280x1024: runCalibration, 3 captures",
          "load 1280x1024: pcl::io::loadPCDFile<PointXYZRGB>", 3.0, "<= 1.5");
    ratio("calibrate 3 captures / 3 x bare PCL load, 2448x2048", "pipeline 2448x2048: runCalibration, 3 captures",
          "load 2448x2048: pcl::io::loadPCDFile<PointXYZRGB>", 3.0, "<= 1.5");
    ratio("gantrycal calibrate process, 3 captures / 3 x bare PCL load, 1280x1024",
          "process 1280x1024: gantrycal calibrate, 3 captures", "load 1280x1024: pcl::io::loadPCDFile<PointXYZRGB>",
          3.0, "<= 1.5");
    ratio("gantrycal calibrate process, 3 captures / 3 x bare PCL load, 2448x2048",
          "process 2448x2048: gantrycal calibrate, 3 captures", "load 2448x2048: pcl::io::loadPCDFile<PointXYZRGB>",
          3.0, "<= 1.5 (issue 6)");
    ratio("gantrycal calibrate process, 3 captures / 3 bare PCL programs, 1280x1024",
          "process 1280x1024: gantrycal calibrate, 3 captures", "process 1280x1024: 3 x bare PCL program, one capture each",
          1.0, "<= 1.2");
    ratio("gantrycal calibrate process, 3 captures / 3 bare PCL programs, 2448x2048",
          "process 2448x2048: gantrycal calibrate, 3 captures", "process 2448x2048: 3 x bare PCL program, one capture each",
          1.0, "<= 1.1");
    ratio("gantrycal --version / bare PCL program, one 1280x1024 binary capture", "startup: gantrycal --version",
          "startup: bare PCL program, one 1280x1024 binary capture", 1.0, "<= 0.3");
    ratio("gantrycal batch, N datasets / N single calibrate runs, 1280x1024",
          "batch 1280x1024: gantrycal batch, N datasets",
          "batch 1280x1024: N x gantrycal calibrate, one after another", 1.0, "<= 0.6");
    ratio("our extraction (board region) / findChessboardCornersSB, 2448x2048",
          "extract 2448x2048: MarkerExtraction chessboard, board region",
          "extract 2448x2048: cv::findChessboardCornersSB, full image", 1.0, "<= 0.5");
    ratio("our extraction (whole image) / findChessboardCornersSB, 2448x2048",
          "extract 2448x2048: MarkerExtraction chessboard, whole image",
          "extract 2448x2048: cv::findChessboardCornersSB, full image", 1.0, "<= 0.5");
    ratio("binary PLY load / binary PCD load, same capture, 2448x2048",
          "load 2448x2048: binary PLY (x y z red green blue), loadCapture",
          "load 2448x2048: binary PCD (x y z rgb), loadCapture", 1.0, "<= 1.1");
    absolute("depth back-projection 2448x2048 (5 MP), float metres", "depth 2448x2048: depthToOrganizedCloud, float metres",
             50.0);
    absolute("closed-form solve (refine=false), 3 x 63 markers", "solve 3x63: closed form (refine=false)", 0.1);
    absolute("solve with refinement, 3 x 63 markers", "solve 3x63: with refinement", 5.0);
    for (const auto& f : gantrycal::bench::figures())
      std::printf("%-70s %8.3f  (%s)   budget %s\n", f.label.c_str(), f.value, f.detail.c_str(),
                  f.budget.empty() ? "-" : f.budget.c_str());
    std::printf("(every benchmark's own time is in Catch's table above)\n");
  }

 private:
  void ratio(const char* label, const std::string& num, const std::string& den, double den_factor,
             const char* budget) const {
    const auto n = timings_.find(num);
    const auto d = timings_.find(den);
    if (n == timings_.end() || d == timings_.end()) return;  // not run (filtered out)
    std::printf("%-70s %8.3f  [%8.3f]   budget %s\n", label, n->second.mean_ns / (den_factor * d->second.mean_ns),
                n->second.min_ns / (den_factor * d->second.min_ns), budget);
  }
  void absolute(const char* label, const std::string& name, double budget_ms) const {
    const auto n = timings_.find(name);
    if (n == timings_.end()) return;
    std::printf("%-70s %8.4f ms [%8.4f ms] budget < %g ms\n", label, n->second.mean_ns * 1e-6,
                n->second.min_ns * 1e-6, budget_ms);
  }

  std::map<std::string, Timing> timings_;
};

}  // namespace

CATCH_REGISTER_LISTENER(BudgetListener)
