#pragma once
// Internal to report.html: its figures as inline SVG (report_figures.cpp, drawn through svg.h).
// Each returns the whole <figure> with its id (docs/outputs.md lists them), ready to be placed
// in a section by report_html.cpp.
#include <gantrycal/pipeline/runner.h>
#include <gantrycal/pipeline/verdict.h>

#include <string>
#include <vector>

namespace gantrycal::pipeline::reporting {

/// The smallest of 1, 2, 5 x 10^n at or above v (v > 0); 1 for v <= 0. A figure's scale ends there.
double niceCeil(double v);

/// One marker of a board map.
struct BoardCell {
  enum Kind { missing, value, left_out };
  Kind kind = missing;
  double value_mm = 0.0;  ///< value and left_out (NaN: none)
  std::string note;       ///< left_out: why; shown on hover and listed below the map
};

/// The board as a grid of cells coloured by `cells[i].value_mm` (0 .. vmax), with its colour
/// scale; markers left out crossed, markers not found dashed; every cell names its marker on
/// hover (<title>), and the markers left out are listed below for print.
std::string boardMap(const Board& board, const std::vector<BoardCell>& cells, double vmax, const std::string& id,
                     const std::string& caption);

/// A compact horizontal bar chart: one bar per label, values in mm, the bars of `highlight` red;
/// a dashed line at `reference` when it is > 0. No values: a line saying so instead.
std::string barChart(const std::string& id, const std::string& title, const std::vector<std::string>& labels,
                     const std::vector<double>& values, const std::vector<bool>& highlight, double reference = 0.0,
                     const std::string& reference_label = "expected");

/// The robot's stops in base projected on axes (a0, a1): the moves from the first stop, the
/// principal directions of the stops (those that constrain the rotation solid), a scale bar.
/// Empty without captures.
std::string robotView(const CalibrationRun& run, int a0, int a1, const std::string& id, const std::string& caption);

/// checks-axes: each of the `seen` checks' error per base axis against its expected 1 sigma
/// (dark band) and 3 sigma (light band), the verdict's tolerance dotted.
std::string checksAxesFigure(const CalibrationRun& run, const Verdict& v,
                             const std::vector<const calib::CheckResult*>& seen);

}  // namespace gantrycal::pipeline::reporting
