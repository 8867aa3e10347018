// Figures of gantrycal_bench that are not a BENCHMARK's time (peak memory, measured by the
// benchmarks themselves): recorded during the run, printed by bench_main.cpp's listener at its
// end, beside the time ratios of the same run.
#pragma once

#include <string>
#include <vector>

namespace gantrycal::bench {

struct Figure {
  std::string label;
  double value = 0.0;
  std::string detail;  // what it is made of, e.g. "120.2 MiB / 83.6 MiB"
  std::string budget;  // "<= 1.5", or "" when the figure is for information
};

inline std::vector<Figure>& figures() {
  static std::vector<Figure> all;
  return all;
}

}  // namespace gantrycal::bench
