// report.html's figures (report_figures.h): board maps, bar charts, the robot's stops, the checks
// per axis. Every one is drawn through Svg (svg.h): data is escaped where it is written, numbers
// are written one way.
#include "report_figures.h"

#include "report_common.h"
#include "svg.h"

#include <fmt/format.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <utility>

namespace gantrycal::pipeline::reporting {

double niceCeil(double v) {
  if (!(v > 0) || !std::isfinite(v)) return 1.0;
  const double p = std::pow(10.0, std::floor(std::log10(v)));
  for (const double m : {1.0, 2.0, 5.0, 10.0}) {
    if (v <= m * p * (1 + 1e-9)) return m * p;
  }
  return 10 * p;
}

namespace {

/// Heat colour of t in [0, 1]: pale yellow (0) through orange and red to dark red (1).
std::string heat(double t) {
  static const double stops[][3] = {{255, 255, 204}, {254, 178, 76}, {240, 59, 32}, {128, 0, 38}};
  t = std::clamp(std::isfinite(t) ? t : 1.0, 0.0, 1.0) * 3.0;
  const int i = std::min(2, static_cast<int>(t));
  const double a = t - i;
  int rgb[3];
  for (int k = 0; k < 3; ++k) rgb[k] = static_cast<int>(std::lround(stops[i][k] + a * (stops[i + 1][k] - stops[i][k])));
  return fmt::format("#{:02x}{:02x}{:02x}", rgb[0], rgb[1], rgb[2]);
}

/// The SVG gradient of heat() with id `id`.
void heatGradient(Svg& svg, const std::string& id) {
  svg.open("linearGradient", {{"id", id}});
  for (int i = 0; i <= 6; ++i) {
    svg.element("stop", {{"offset", SvgNumber::fraction(i / 6.0)}, {"stop-color", heat(i / 6.0)}});
  }
  svg.close();
}

/// Where marker `index` sits on the board map, in cells: its [row, col] (ChArUco: the corner id
/// row by row), odd rows of an asymmetric grid half a cell to the right.
std::pair<double, double> cellOf(const Board& board, int index) {
  const int cols = std::max(1, board.cols);
  const MarkerRef ref = board.marker(index);
  const int row = ref.isId() ? ref.id / cols : ref.row;
  const int col = ref.isId() ? ref.id % cols : ref.col;
  const double shift = board.pattern == Pattern::asymmetric_circles && row % 2 == 1 ? 0.5 : 0.0;
  return {row, col + shift};
}

/// A board map's frame: cells of kCell px from (kLeft, kTop), the colour scale below them.
struct BoardMapFrame {
  static constexpr int kCell = 26, kLeft = 30, kTop = 22, kBarWidth = 150;
  int width = 0, height = 0;
  int bar_y = 0;  ///< top of the colour scale

  explicit BoardMapFrame(const Board& board) {
    const double shift = board.pattern == Pattern::asymmetric_circles ? 0.5 : 0.0;
    const int grid_w = static_cast<int>(std::ceil((board.cols + shift) * kCell));
    width = std::max(kLeft + grid_w + 10, 250);
    bar_y = kTop + board.rows * kCell + 14;
    height = bar_y + 44;
  }
};

/// The column numbers above a grid board, the row numbers left of it.
void boardMapAxes(Svg& svg, const Board& board) {
  using F = BoardMapFrame;
  for (int c = 0; c < board.cols; ++c) {
    svg.element("text", {{"x", F::kLeft + c * F::kCell + F::kCell / 2}, {"y", F::kTop - 6}, {"class", "ax"},
                         {"text-anchor", "middle"}},
                std::to_string(c));
  }
  for (int r = 0; r < board.rows; ++r) {
    svg.element("text", {{"x", F::kLeft - 6}, {"y", F::kTop + r * F::kCell + F::kCell / 2 + 4}, {"class", "ax"},
                         {"text-anchor", "end"}},
                std::to_string(r));
  }
}

/// Marker `index`'s cell, named on hover; a marker left out is crossed and added to `left_out`.
void boardMapCell(Svg& svg, const Board& board, int index, const BoardCell& bc, double vmax,
                  std::vector<std::string>& left_out) {
  using F = BoardMapFrame;
  const auto [row, col] = cellOf(board, index);
  const double x = F::kLeft + col * F::kCell + 2, y = F::kTop + row * F::kCell + 2;
  const int w = F::kCell - 4;
  const std::string name = markerText(board, index);
  std::string title = "marker " + name + ": ";
  SvgAttributes rect = {{"x", x}, {"y", y}, {"width", w}, {"height", w}, {"rx", 3}};
  switch (bc.kind) {
    case BoardCell::missing:
      title += "not found or not measured here";
      rect.insert(rect.end(), {{"fill", "#fff"}, {"stroke", "#bbb"}, {"stroke-dasharray", "2 2"}});
      break;
    case BoardCell::value:
      title += fixed(bc.value_mm) + " mm";
      rect.insert(rect.end(), {{"fill", heat(bc.value_mm / vmax)}, {"stroke", "#999"}, {"stroke-width", 0.5}});
      break;
    case BoardCell::left_out:
      title += "left out, " + bc.note + (std::isfinite(bc.value_mm) ? " (" + fixed(bc.value_mm) + " mm)" : "");
      rect.insert(rect.end(), {{"fill", std::isfinite(bc.value_mm) ? heat(bc.value_mm / vmax) : "#ddd"},
                               {"stroke", "#000"}, {"stroke-width", 1.5}});
      left_out.push_back(name + " " + bc.note);
      break;
  }
  svg.open("g").element("title", {}, title).element("rect", rect);
  if (bc.kind == BoardCell::left_out) {
    const int d = w - 8;
    svg.element("path", {{"d", SvgPath().to('M', {x + 4, y + 4}).to('l', {d, d}).to('m', {0, -d}).to('l', {-d, d})},
                         {"stroke", "#000"}, {"stroke-width", 2}});
  }
  if (!board.isGrid()) {
    svg.element("text", {{"x", x + w / 2.0}, {"y", y + w / 2.0 + 3}, {"class", "id"}, {"text-anchor", "middle"}},
                std::to_string(board.marker(index).id));
  }
  svg.close();
}

/// The colour scale from 0 to vmax below the map, then the symbols of markers not found and
/// left out.
void boardMapLegend(Svg& svg, const BoardMapFrame& frame, const std::string& id, double vmax) {
  using F = BoardMapFrame;
  const int left = F::kLeft, bar_y = frame.bar_y;
  svg.element("rect", {{"x", left}, {"y", bar_y}, {"width", F::kBarWidth}, {"height", 10},
                       {"fill", "url(#" + id + "-grad)"}, {"stroke", "#999"}, {"stroke-width", 0.5}});
  for (int k = 0; k <= 2; ++k) {
    svg.element("text", {{"x", left + k * F::kBarWidth / 2}, {"y", bar_y + 22}, {"class", "ax"},
                         {"text-anchor", "middle"}},
                fmt::format("{:g}", vmax * k / 2.0));
  }
  svg.element("text", {{"x", left + F::kBarWidth + 6}, {"y", bar_y + 9}, {"class", "ax"}}, "mm");
  const SvgPath cross = SvgPath().to('M', {left + 82, bar_y + 30}).to('l', {6, 6}).to('m', {0, -6}).to('l', {-6, 6});
  svg.element("rect", {{"x", left}, {"y", bar_y + 28}, {"width", 10}, {"height", 10}, {"fill", "#fff"},
                       {"stroke", "#bbb"}, {"stroke-dasharray", "2 2"}})
      .element("text", {{"x", left + 14}, {"y", bar_y + 37}, {"class", "ax"}}, "not found")
      .element("rect", {{"x", left + 80}, {"y", bar_y + 28}, {"width", 10}, {"height", 10}, {"fill", "#ddd"},
                        {"stroke", "#000"}})
      .element("path", {{"d", cross}, {"stroke", "#000"}})
      .element("text", {{"x", left + 94}, {"y", bar_y + 37}, {"class", "ax"}}, "left out");
}

}  // namespace

std::string boardMap(const Board& board, const std::vector<BoardCell>& cells, double vmax, const std::string& id,
                     const std::string& caption) {
  const BoardMapFrame frame(board);
  Svg svg;
  svg.open("figure", {{"id", id}, {"class", "boardmap"}})
      .element("figcaption", {}, caption)
      .open("svg", {{"viewBox", svgNumbers({0, 0, frame.width, frame.height})},
                    {"width", frame.width},
                    {"role", "img"},
                    {"aria-label", caption}})
      .open("defs");
  heatGradient(svg, id + "-grad");
  svg.close();
  if (board.isGrid()) boardMapAxes(svg, board);
  std::vector<std::string> left_out;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    boardMapCell(svg, board, static_cast<int>(i), cells[i], vmax, left_out);
  }
  boardMapLegend(svg, frame, id, vmax);
  svg.close();
  if (!left_out.empty()) {
    std::string list;
    for (const auto& l : left_out) list += (list.empty() ? "" : "; ") + l;
    svg.element("p", {{"class", "note"}}, "left out: " + list);
  }
  svg.close();
  return std::move(svg).str();
}

std::string barChart(const std::string& id, const std::string& title, const std::vector<std::string>& labels,
                     const std::vector<double>& values, const std::vector<bool>& highlight, double reference,
                     const std::string& reference_label) {
  Svg svg;
  if (values.empty()) return std::move(svg.element("p", {}, title + ": none.")).str();
  const double vmax = std::max(reference, *std::max_element(values.begin(), values.end()));
  const double top = vmax > 0 ? vmax * 1.1 : 1.0;
  const int bar = 14, gap = 4, left = 70, width = 380;
  const int height = static_cast<int>(values.size()) * (bar + gap) + 30;
  svg.open("figure", {{"id", id}})
      .element("figcaption", {}, title)
      .open("svg", {{"viewBox", svgNumbers({0, 0, left + width + 80, height})}, {"width", left + width + 80},
                    {"role", "img"}});
  for (std::size_t i = 0; i < values.size(); ++i) {
    const int y = static_cast<int>(i) * (bar + gap) + 4;
    const double w = std::max(0.0, values[i]) / top * width;
    svg.element("text", {{"x", left - 6}, {"y", y + bar - 3}, {"text-anchor", "end"}, {"class", "ax"}}, labels[i])
        .element("rect", {{"x", left}, {"y", y}, {"width", w}, {"height", bar},
                          {"fill", highlight.size() > i && highlight[i] ? "#d9534f" : "#4a7fb5"}})
        .element("text", {{"x", left + static_cast<int>(w) + 4}, {"y", y + bar - 3}, {"class", "ax"}},
                 fixed(values[i]));
  }
  if (reference > 0) {
    const double x = left + reference / top * width;
    svg.element("line", {{"x1", x}, {"y1", 0}, {"x2", x}, {"y2", height - 20}, {"stroke", "#888"},
                         {"stroke-dasharray", "4 3"}})
        .element("text", {{"x", x}, {"y", height - 6}, {"class", "ax"}, {"text-anchor", "middle"}},
                 reference_label + ' ' + fixed(reference));
  }
  svg.close().close();
  return std::move(svg).str();
}

namespace {

/// Where a robot view puts the stops: the view's extent over the stops and the directions'
/// segments, at least 10 mm and no axis under 0.3 of the other, centred in width x height with
/// a margin of kPad.
struct RobotViewLayout {
  static constexpr int kWidth = 340, kHeight = 260, kPad = 40;
  int a0 = 0, a1 = 1;
  double span = 0.0;  ///< the larger extent, mm
  double c0 = 0.0, c1 = 0.0;
  double scale = 1.0;  ///< px per mm

  /// The projection of p in px (y down).
  std::pair<double, double> px(const Eigen::Vector3d& p) const {
    return {kWidth / 2.0 + (p(a0) - c0) * scale, kHeight / 2.0 - (p(a1) - c1) * scale};
  }
};

using Segment = std::pair<Eigen::Vector3d, Eigen::Vector3d>;

/// The principal directions of the stops as segments through their centre, as long as their
/// extent (those over 0.5 mm).
std::vector<Segment> directionSegments(const Dataset& ds, const calib::SolveResult* s) {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& c : ds.captures) centre += c.robot_mm;
  centre /= static_cast<double>(ds.captures.size());
  std::vector<Segment> dirs;
  if (s) {
    for (int j = 0; j < 3; ++j) {
      const double e = s->motion.extent_mm(j);
      if (e > 0.5) {
        const Eigen::Vector3d half = 0.5 * e * s->motion.directions.col(j);
        dirs.emplace_back(centre - half, centre + half);
      }
    }
  }
  return dirs;
}

RobotViewLayout robotViewLayout(const Dataset& ds, const std::vector<Segment>& dirs, int a0, int a1) {
  double lo0 = 1e300, hi0 = -1e300, lo1 = 1e300, hi1 = -1e300;
  auto grow = [&](const Eigen::Vector3d& p) {
    lo0 = std::min(lo0, p(a0)); hi0 = std::max(hi0, p(a0));
    lo1 = std::min(lo1, p(a1)); hi1 = std::max(hi1, p(a1));
  };
  for (const auto& c : ds.captures) grow(c.robot_mm);
  for (const auto& d : dirs) { grow(d.first); grow(d.second); }
  RobotViewLayout l;
  l.a0 = a0;
  l.a1 = a1;
  l.span = std::max({hi0 - lo0, hi1 - lo1, 10.0});
  const double s0 = std::max(hi0 - lo0, 0.3 * l.span), s1 = std::max(hi1 - lo1, 0.3 * l.span);
  l.c0 = (lo0 + hi0) / 2;
  l.c1 = (lo1 + hi1) / 2;
  l.scale = std::min((l.kWidth - 2 * l.kPad) / s0, (l.kHeight - 2 * l.kPad) / s1);
  return l;
}

/// The view's frame: background, the axis glyph (bottom left) and a scale bar (bottom right).
void robotViewFrame(Svg& svg, const RobotViewLayout& l, const std::string& id) {
  static const char* names[] = {"X", "Y", "Z"};
  const int width = l.kWidth, height = l.kHeight;
  svg.element("rect", {{"x", 0.5}, {"y", 0.5}, {"width", width - 1}, {"height", height - 1}, {"fill", "#fbfbfb"},
                       {"stroke", "#ddd"}});
  const SvgPath glyph = SvgPath().to('M', {12, height - 12}).to('h', {28}).to('M', {12, height - 12}).to('v', {-28});
  svg.element("path", {{"d", glyph}, {"stroke", "#444"}, {"marker-end", "url(#" + id + "-arrow)"}})
      .element("text", {{"x", 44}, {"y", height - 9}, {"class", "ax"}}, names[l.a0])
      .element("text", {{"x", 8}, {"y", height - 44}, {"class", "ax"}}, names[l.a1]);
  const double bar_mm = niceCeil(l.span / 4) / (niceCeil(l.span / 4) * l.scale > 110 ? 2 : 1);
  const double bar_px = bar_mm * l.scale;
  svg.element("path", {{"d", SvgPath().to('M', {width - 12 - bar_px, height - 12}).to('h', {bar_px})},
                       {"stroke", "#222"}, {"stroke-width", 2}})
      .element("text", {{"x", width - 12 - bar_px / 2}, {"y", height - 17}, {"class", "ax"}, {"text-anchor", "middle"}},
               fmt::format("{:g} mm", bar_mm));
}

/// The principal directions, solid where they constrain the rotation, each named on hover.
void robotViewDirections(Svg& svg, const RobotViewLayout& l, const std::vector<Segment>& dirs,
                         const calib::SolveResult* s) {
  static const char* colours[] = {"#1565c0", "#2e7d32", "#ef6c00"};
  for (std::size_t j = 0; j < dirs.size(); ++j) {
    const auto [x0, y0] = l.px(dirs[j].first);
    const auto [x1, y1] = l.px(dirs[j].second);
    const bool constrains = s && static_cast<int>(j) < s->motion.rank;
    SvgAttributes line = {{"x1", x0}, {"y1", y0}, {"x2", x1}, {"y2", y1}, {"stroke", colours[j]},
                          {"stroke-width", constrains ? SvgValue(3) : SvgValue(1.5)}, {"opacity", "0.55"}};
    if (!constrains) line.push_back({"stroke-dasharray", "5 4"});
    svg.open("line", line)
        .element("title", {},
                 fmt::format("direction {}: extent {:.1f} mm{}", j + 1, s->motion.extent_mm(static_cast<int>(j)),
                             constrains ? ", constrains the rotation" : ", too short to constrain the rotation"))
        .close();
  }
}

/// An arrow from the first stop to each other one, short of it by the stop's radius.
void robotViewMoves(Svg& svg, const RobotViewLayout& l, const Dataset& ds, const std::string& id) {
  const auto [fx, fy] = l.px(ds.captures.front().robot_mm);
  for (std::size_t k = 1; k < ds.captures.size(); ++k) {
    const auto [x, y] = l.px(ds.captures[k].robot_mm);
    const double len = std::hypot(x - fx, y - fy);
    if (len < 3) continue;  // a move along the viewing direction
    const double shorten = 6 / len;
    svg.element("line", {{"x1", fx}, {"y1", fy}, {"x2", x - (x - fx) * shorten}, {"y2", y - (y - fy) * shorten},
                         {"stroke", "#555"}, {"marker-end", "url(#" + id + "-arrow)"}});
  }
}

/// Every stop, named on hover, the first red; stops that fall on one point of this view share one
/// label ("origin, y").
void robotViewStops(Svg& svg, const RobotViewLayout& l, const Dataset& ds) {
  std::vector<std::string> labels(ds.captures.size());
  for (std::size_t k = 0; k < ds.captures.size(); ++k) {
    const auto [x, y] = l.px(ds.captures[k].robot_mm);
    std::size_t first = k;
    for (std::size_t j = 0; j < k && first == k; ++j) {
      const auto [xj, yj] = l.px(ds.captures[j].robot_mm);
      if (std::hypot(x - xj, y - yj) < 8) first = j;
    }
    labels[first] += (labels[first].empty() ? "" : ", ") + ds.captures[k].id;
  }
  // Last stop first, so that the first (red) stays visible where other stops fall on it.
  for (std::size_t k = ds.captures.size(); k-- > 0;) {
    const auto& c = ds.captures[k];
    const auto [x, y] = l.px(c.robot_mm);
    svg.open("g")
        .element("title", {},
                 fmt::format("capture '{}': robot [{:.3f}, {:.3f}, {:.3f}] mm", c.id, c.robot_mm.x(), c.robot_mm.y(),
                             c.robot_mm.z()))
        .element("circle", {{"cx", x}, {"cy", y}, {"r", 4.5}, {"fill", k == 0 ? "#c62828" : "#222"}});
    if (!labels[k].empty()) {
      const bool right = x > l.kWidth * 0.6;  // labels of stops on the right end left of them
      svg.element("text", {{"x", right ? x - 7 : x + 7}, {"y", y - 6}, {"class", "lbl"},
                           {"text-anchor", right ? "end" : "start"}},
                  labels[k]);
    }
    svg.close();
  }
}

}  // namespace

std::string robotView(const CalibrationRun& run, int a0, int a1, const std::string& id, const std::string& caption) {
  const Dataset& ds = run.dataset;
  const calib::SolveResult* s = run.eye_in_hand ? &*run.eye_in_hand : nullptr;
  if (ds.captures.empty()) return {};
  const std::vector<Segment> dirs = directionSegments(ds, s);
  const RobotViewLayout l = robotViewLayout(ds, dirs, a0, a1);
  Svg svg;
  svg.open("figure", {{"id", id}})
      .element("figcaption", {}, caption)
      .open("svg", {{"viewBox", svgNumbers({0, 0, l.kWidth, l.kHeight})}, {"width", l.kWidth}, {"role", "img"}})
      .open("defs")
      .open("marker", {{"id", id + "-arrow"}, {"viewBox", svgNumbers({0, 0, 10, 10})}, {"refX", 9}, {"refY", 5},
                       {"markerWidth", 7}, {"markerHeight", 7}, {"orient", "auto"}})
      .element("path", {{"d", SvgPath().to('M', {0, 0}).to('L', {10, 5}).to('L', {0, 10}).to('z')}, {"fill", "#555"}})
      .close()
      .close();
  robotViewFrame(svg, l, id);
  robotViewDirections(svg, l, dirs, s);
  robotViewMoves(svg, l, ds, id);
  robotViewStops(svg, l, ds);
  svg.close().close();
  return std::move(svg).str();
}

namespace {

/// A check's expected error per axis against a touch: the prediction's sigma and the touch's
/// noise (expected_error_mm^2 = sum of the prediction's variances + 3 touch variances).
Eigen::Vector3d expectedSigma(const calib::CheckResult& c) {
  const double touch_sq =
      std::max(0.0, (c.expected_error_mm * c.expected_error_mm - c.predicted_sigma_mm.squaredNorm()) / 3.0);
  return Eigen::Vector3d((c.predicted_sigma_mm.cwiseAbs2().array() + touch_sq).sqrt());
}

/// checks-axes' panels: one per base axis, each from -range to +range mm (range: a nice number
/// above every error, 3 sigma band and the tolerance), one row per check.
struct ChecksAxesLayout {
  static constexpr int kLabelWidth = 64, kPanel = 170, kGap = 24, kRow = 22, kTop = 26;
  double range = 0.0;
  int width = 0, height = 0;

  ChecksAxesLayout(const Verdict& v, const std::vector<const calib::CheckResult*>& seen) {
    range = v.tolerance_mm;
    for (const auto* c : seen) {
      range = std::max({range, c->error_mm.cwiseAbs().maxCoeff(), 3 * expectedSigma(*c).maxCoeff()});
    }
    range = niceCeil(range * 1.05);
    width = kLabelWidth + 3 * kPanel + 2 * kGap + 6;
    height = kTop + static_cast<int>(seen.size()) * kRow + 24;
  }
  /// Where `value` mm lies on the panel of `axis`, px.
  double xOf(int axis, double value) const {
    return kLabelWidth + axis * (kPanel + kGap) + kPanel / 2.0 + value / range * (kPanel / 2.0);
  }
};

const char* const kAxisNames[] = {"x", "y", "z"};

/// Panel `a`: its name, the zero line, the scale and the tolerance when it is in range.
void checksAxisPanel(Svg& svg, const ChecksAxesLayout& l, int a, double tolerance_mm) {
  using L = ChecksAxesLayout;
  const double range = l.range, x0 = l.xOf(a, -range), x1 = l.xOf(a, range), xc = l.xOf(a, 0);
  svg.element("text", {{"x", xc}, {"y", 12}, {"class", "lbl"}, {"text-anchor", "middle"}}, kAxisNames[a])
      .element("line", {{"x1", xc}, {"y1", L::kTop - 6}, {"x2", xc}, {"y2", l.height - 20}, {"stroke", "#999"}})
      .element("line", {{"x1", x0}, {"y1", l.height - 20}, {"x2", x1}, {"y2", l.height - 20}, {"stroke", "#999"}});
  for (const double t : {-range, 0.0, range}) {
    svg.element("text", {{"x", l.xOf(a, t)}, {"y", l.height - 6}, {"class", "ax"},
                         {"text-anchor", t < 0 ? "start" : t > 0 ? "end" : "middle"}},
                t == 0 ? std::string("0") : fmt::format("{:+g}", t));
  }
  if (tolerance_mm > 0 && tolerance_mm <= range) {
    for (const double t : {-tolerance_mm, tolerance_mm}) {
      svg.element("line", {{"x1", l.xOf(a, t)}, {"y1", L::kTop - 6}, {"x2", l.xOf(a, t)}, {"y2", l.height - 20},
                           {"stroke", "#c62828"}, {"stroke-dasharray", "2 3"}});
    }
  }
}

/// Row `i`: the check's marker, then per axis its bands and its error (red when the check is
/// outside the tolerance), the numbers on hover.
void checkRow(Svg& svg, const ChecksAxesLayout& l, std::size_t i, const std::string& name, const calib::CheckResult& c,
              bool outside) {
  using L = ChecksAxesLayout;
  const int y = L::kTop + static_cast<int>(i) * L::kRow;
  svg.element("text", {{"x", L::kLabelWidth - 6}, {"y", y + 14}, {"class", "lbl"}, {"text-anchor", "end"}}, name);
  const Eigen::Vector3d expected = expectedSigma(c);
  for (int a = 0; a < 3; ++a) {
    const double sigma = expected(a);
    for (const double k : {3.0, 1.0}) {
      const double lo = l.xOf(a, std::max(-l.range, -k * sigma)), hi = l.xOf(a, std::min(l.range, k * sigma));
      svg.element("rect", {{"x", lo}, {"y", y + 4}, {"width", hi - lo}, {"height", 12},
                           {"fill", k > 1 ? "#dbe7f3" : "#a9c4e0"}});
    }
    const double e = std::clamp(c.error_mm(a), -l.range, l.range);
    svg.open("circle", {{"cx", l.xOf(a, e)}, {"cy", y + 10}, {"r", 4}, {"fill", outside ? "#c62828" : "#222"}})
        .element("title", {},
                 fmt::format("marker {} {}: measured {:.4f}, predicted {:.4f}, error {:+.4f} mm, expected 1 "
                             "sigma {:.4f} mm",
                             name, kAxisNames[a], c.measured_mm(a), c.predicted_mm(a), c.error_mm(a), sigma))
        .close();
  }
}

}  // namespace

std::string checksAxesFigure(const CalibrationRun& run, const Verdict& v,
                             const std::vector<const calib::CheckResult*>& seen) {
  const ChecksAxesLayout l(v, seen);
  Svg svg;
  svg.open("figure", {{"id", "checks-axes"}})
      .open("figcaption")
      .literal("Check error per base axis, predicted - touched (mm); bands: the expected error's 1 and 3 sigma "
               "(prediction and touch); dotted: the tolerance")
      .close()
      .open("svg", {{"viewBox", svgNumbers({0, 0, l.width, l.height})}, {"width", l.width}, {"role", "img"}});
  for (int a = 0; a < 3; ++a) checksAxisPanel(svg, l, a, v.tolerance_mm);
  for (std::size_t i = 0; i < seen.size(); ++i) {
    const calib::CheckResult& c = *seen[i];
    const bool outside = v.tolerance_mm > 0 && c.error_norm_mm > v.tolerance_mm;
    checkRow(svg, l, i, markerText(run.dataset.board, c.marker), c, outside);
  }
  svg.close().close();
  return std::move(svg).str();
}

}  // namespace gantrycal::pipeline::reporting
