// Shared by the files of gantrycal_bench: the simulated datasets every benchmark runs on, made
// once per run in a temporary folder removed at exit (docs/benchmarks.md says what they are).
#pragma once

#include <gantrycal/pipeline/dataset.h>
#include <gantrycal/pipeline/simulator.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <system_error>
#include <vector>

#include <Eigen/Core>

#include <unistd.h>

namespace gantrycal::bench {

namespace fs = std::filesystem;

struct SimulatedSet {
  std::string size;  // "1280x1024"
  pipeline::SimulationResult sim;
  pipeline::Dataset dataset;  // as loadDataset reads it back (paths resolved)
};

// The simulated datasets, made once, in a temporary folder removed at exit.
class Simulated {
 public:
  Simulated() {
    root_ = fs::temp_directory_path() / ("gantrycal_bench_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
    small_ = make(1280, 1024, pipeline::Pattern::chessboard);
    large_ = make(2448, 2048, pipeline::Pattern::chessboard);
    circles_ = make(2448, 2048, pipeline::Pattern::circles);
  }
  ~Simulated() {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }
  Simulated(const Simulated&) = delete;
  Simulated& operator=(const Simulated&) = delete;

  const SimulatedSet& get(int width) const { return width == 1280 ? small_ : large_; }
  const SimulatedSet& circles() const { return circles_; }
  /// 2448x2048 chessboard with 6 captures (reference and 5 moves), made on first use: peak memory
  /// must not grow with the number of captures.
  const SimulatedSet& sixCaptures() const {
    std::call_once(six_once_, [this] {
      six_ = std::make_unique<SimulatedSet>(make(2448, 2048, pipeline::Pattern::chessboard,
                                                 {{60, 0, 0}, {0, 60, 0}, {60, 60, 0}, {0, 0, 40}, {-40, 30, -20}}));
    });
    return *six_;
  }
  const fs::path& root() const { return root_; }

 private:
  SimulatedSet make(int width, int height, pipeline::Pattern pattern,
                    std::vector<Eigen::Vector3d> moves = {}) const {
    pipeline::SimulatorOptions options;  // preset "good": 3 captures (reference, +X, +Y), clutter
    options.width_px = width;
    options.height_px = height;
    options.board.pattern = pattern;  // 7 x 9 markers at 15 mm
    options.pcd_encoding = filters::PcdDataFormat::binary_compressed;
    options.cloud_colour = pipeline::CloudColour::rgb;
    if (!moves.empty()) options.moves_mm = moves;
    SimulatedSet set;
    set.size = std::to_string(width) + "x" + std::to_string(height);
    const std::string folder = set.size + "_" + std::string(calib::toString(pattern)) + "_" +
                               std::to_string(options.moves_mm.size() + 1) + "captures";
    const auto t0 = std::chrono::steady_clock::now();
    set.sim = pipeline::simulateDataset(options, root_ / folder);
    set.dataset = pipeline::loadDataset(set.sim.dataset_file);
    std::printf("simulated %s: %zu captures in %.1f s\n", folder.c_str(), set.dataset.captures.size(),
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    return set;
  }

  fs::path root_;
  SimulatedSet small_;
  SimulatedSet large_;
  SimulatedSet circles_;
  mutable std::once_flag six_once_;
  mutable std::unique_ptr<SimulatedSet> six_;
};

inline const Simulated& simulated() {
  static const Simulated instance;
  return instance;
}

}  // namespace gantrycal::bench
