// report.html (docs/outputs.md): one self-contained page — the verdict, the result, the checks,
// every capture, the residuals, the robot's moves, the rulers and the configuration, with its
// figures as inline SVG; its stylesheet is report.css (embedded at build time).
#include <gantrycal/pipeline/report.h>

#include "report_common.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

namespace gantrycal::pipeline {

/// report.css as text: generated from pipeline/src/report.css when the library is built
/// (pipeline/CMakeLists.txt, cmake/GantrycalEmbedStylesheet.cmake).
extern const char kReportCss[];

using reporting::markerText;
using reporting::outlierObservations;
using reporting::quaternion;
using reporting::seenChecks;
using reporting::verdictStateName;

std::string htmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char ch : text) {
    switch (ch) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += ch;
    }
  }
  return out;
}

namespace {

std::string f(double v, int decimals = 4) { return fmt::format("{:.{}f}", v, decimals); }

std::string base64(const std::string& bytes) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned n = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    out += table[(n >> 18) & 63];
    out += table[(n >> 12) & 63];
    out += table[(n >> 6) & 63];
    out += table[n & 63];
  }
  if (i + 1 == bytes.size()) {
    const unsigned n = static_cast<unsigned char>(bytes[i]) << 16;
    out += table[(n >> 18) & 63];
    out += table[(n >> 12) & 63];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    const unsigned n = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8);
    out += table[(n >> 18) & 63];
    out += table[(n >> 12) & 63];
    out += table[(n >> 6) & 63];
    out += '=';
  }
  return out;
}

/// The capture's annotated picture (runner.cpp writes it as JPEG) as a data: URI.
std::string pictureUri(const std::string& jpeg) { return "data:image/jpeg;base64," + base64(jpeg); }

/// The smallest of 1, 2, 5 x 10^n at or above v (v > 0); 1 for v <= 0.
double niceCeil(double v) {
  if (!(v > 0) || !std::isfinite(v)) return 1.0;
  const double p = std::pow(10.0, std::floor(std::log10(v)));
  for (const double m : {1.0, 2.0, 5.0, 10.0}) {
    if (v <= m * p * (1 + 1e-9)) return m * p;
  }
  return 10 * p;
}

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
std::string heatGradient(const std::string& id) {
  std::string g = "<linearGradient id='" + id + "'>";
  for (int i = 0; i <= 6; ++i) g += fmt::format("<stop offset='{:.3f}' stop-color='{}'/>", i / 6.0, heat(i / 6.0));
  return g + "</linearGradient>";
}

/// One marker of a board map.
struct BoardCell {
  enum Kind { missing, value, left_out };
  Kind kind = missing;
  double value_mm = 0.0;  ///< value and left_out (NaN: none)
  std::string note;       ///< left_out: why; shown on hover and listed below the map
};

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

/// The board as a grid of cells coloured by `cells[i].value_mm` (0 .. vmax), with its colour
/// scale; markers left out crossed, markers not found dashed; every cell names its marker on
/// hover (<title>), and the markers left out are listed below for print.
std::string boardMap(const Board& board, const std::vector<BoardCell>& cells, double vmax, const std::string& id,
                     const std::string& caption) {
  const int cell = 26, left = 30, top = 22;
  const double shift = board.pattern == Pattern::asymmetric_circles ? 0.5 : 0.0;
  const int grid_w = static_cast<int>(std::ceil((board.cols + shift) * cell));
  const int width = std::max(left + grid_w + 10, 250), bar_y = top + board.rows * cell + 14;
  const int height = bar_y + 44;
  std::ostringstream svg;
  svg << "<figure id='" << id << "' class='boardmap'><figcaption>" << htmlEscape(caption) << "</figcaption>"
      << "<svg viewBox='0 0 " << width << ' ' << height << "' width='" << width << "' role='img' aria-label='"
      << htmlEscape(caption) << "'><defs>" << heatGradient(id + "-grad") << "</defs>";
  if (board.isGrid()) {
    for (int c = 0; c < board.cols; ++c) {
      svg << "<text x='" << left + c * cell + cell / 2 << "' y='" << top - 6 << "' class='ax' text-anchor='middle'>" << c
          << "</text>";
    }
    for (int r = 0; r < board.rows; ++r) {
      svg << "<text x='" << left - 6 << "' y='" << top + r * cell + cell / 2 + 4 << "' class='ax' text-anchor='end'>"
          << r << "</text>";
    }
  }
  std::vector<std::string> left_out;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const BoardCell& bc = cells[i];
    const int index = static_cast<int>(i);
    const auto [row, col] = cellOf(board, index);
    const double x = left + col * cell + 2, y = top + row * cell + 2, w = cell - 4;
    const std::string name = markerText(board, index);
    std::string title = "marker " + name + ": ";
    std::string fill = "#fff", extra;
    switch (bc.kind) {
      case BoardCell::missing:
        title += "not found or not measured here";
        extra = " stroke='#bbb' stroke-dasharray='2 2'";
        break;
      case BoardCell::value:
        title += f(bc.value_mm) + " mm";
        fill = heat(bc.value_mm / vmax);
        extra = " stroke='#999' stroke-width='0.5'";
        break;
      case BoardCell::left_out:
        title += "left out, " + bc.note + (std::isfinite(bc.value_mm) ? " (" + f(bc.value_mm) + " mm)" : "");
        fill = std::isfinite(bc.value_mm) ? heat(bc.value_mm / vmax) : "#ddd";
        extra = " stroke='#000' stroke-width='1.5'";
        left_out.push_back(name + " " + bc.note);
        break;
    }
    svg << "<g><title>" << htmlEscape(title) << "</title><rect x='" << f(x, 1) << "' y='" << f(y, 1) << "' width='" << w
        << "' height='" << w << "' rx='3' fill='" << fill << "'" << extra << "/>";
    if (bc.kind == BoardCell::left_out) {
      svg << "<path d='M" << f(x + 4, 1) << ' ' << f(y + 4, 1) << "l" << w - 8 << ' ' << w - 8 << "m0 " << -(w - 8)
          << "l" << -(w - 8) << ' ' << w - 8 << "' stroke='#000' stroke-width='2'/>";
    }
    if (!board.isGrid()) {
      svg << "<text x='" << f(x + w / 2.0, 1) << "' y='" << f(y + w / 2.0 + 3, 1)
          << "' class='id' text-anchor='middle'>" << board.marker(index).id << "</text>";
    }
    svg << "</g>";
  }
  // The colour scale, then the symbols.
  const int bar_w = 150;
  svg << "<rect x='" << left << "' y='" << bar_y << "' width='" << bar_w << "' height='10' fill='url(#" << id
      << "-grad)' stroke='#999' stroke-width='0.5'/>";
  for (int k = 0; k <= 2; ++k) {
    svg << "<text x='" << left + k * bar_w / 2 << "' y='" << bar_y + 22 << "' class='ax' text-anchor='middle'>"
        << fmt::format("{:g}", vmax * k / 2.0) << "</text>";
  }
  svg << "<text x='" << left + bar_w + 6 << "' y='" << bar_y + 9 << "' class='ax'>mm</text>";
  svg << "<rect x='" << left << "' y='" << bar_y + 28 << "' width='10' height='10' fill='#fff' stroke='#bbb' "
      << "stroke-dasharray='2 2'/><text x='" << left + 14 << "' y='" << bar_y + 37 << "' class='ax'>not found</text>"
      << "<rect x='" << left + 80 << "' y='" << bar_y + 28 << "' width='10' height='10' fill='#ddd' stroke='#000'/>"
      << "<path d='M" << left + 82 << ' ' << bar_y + 30 << "l6 6m0 -6l-6 6' stroke='#000'/><text x='" << left + 94
      << "' y='" << bar_y + 37 << "' class='ax'>left out</text>";
  svg << "</svg>";
  if (!left_out.empty()) {
    std::string list;
    for (const auto& l : left_out) list += (list.empty() ? "" : "; ") + l;
    svg << "<p class='note'>left out: " << htmlEscape(list) << "</p>";
  }
  svg << "</figure>";
  return svg.str();
}

/// Each valid marker's residual in each capture, mm: |b_km - mean_k b_km| of its base position
/// b_km = robot_k + base_R_tool R C p_km (t cancels out; C the sensor's correction when the solve
/// made one), the mean over the captures where it is not an outlier. NaN where there is none
/// (seen once, or not valid).
std::vector<std::vector<double>> captureResiduals(const CalibrationRun& run,
                                                  const std::set<std::pair<int, int>>& outliers) {
  const Dataset& ds = run.dataset;
  const int markers = std::max(ds.board.markerCount(), 1);
  const calib::SolveResult& s = *run.solve;
  const Eigen::Matrix3d r =
      ds.base_R_tool * s.tool_R_sensor * (s.sensor_corrected ? s.sensor_correction : Eigen::Matrix3d::Identity());
  std::vector<Eigen::Vector3d> sum(static_cast<std::size_t>(markers), Eigen::Vector3d::Zero());
  std::vector<int> count(static_cast<std::size_t>(markers), 0);
  std::vector<std::vector<std::pair<int, Eigen::Vector3d>>> base(run.captures.size());
  for (std::size_t k = 0; k < run.captures.size(); ++k) {
    const CaptureResult& c = run.captures[k];
    const Eigen::Vector3d robot = ds.captures[static_cast<std::size_t>(c.index)].robot_mm;
    for (const auto& m : c.markers) {
      if (!m.valid() || m.id < 0 || m.id >= markers) continue;
      const Eigen::Vector3d b = robot + r * Eigen::Vector3d(m.x, m.y, m.z);
      base[k].emplace_back(m.id, b);
      if (outliers.count({c.index, m.id})) continue;
      sum[static_cast<std::size_t>(m.id)] += b;
      ++count[static_cast<std::size_t>(m.id)];
    }
  }
  std::vector<std::vector<double>> out(run.captures.size(),
                                       std::vector<double>(static_cast<std::size_t>(markers), std::nan("")));
  for (std::size_t k = 0; k < run.captures.size(); ++k) {
    for (const auto& [id, b] : base[k]) {
      const auto i = static_cast<std::size_t>(id);
      const bool outlier = outliers.count({run.captures[k].index, id}) > 0;
      const int others = count[i] - (outlier ? 0 : 1);
      if (others < 1) continue;
      out[k][i] = (b - sum[i] / count[i]).norm();
    }
  }
  return out;
}

/// An image that enlarges when clicked (CSS :target, no script) and closes back to `back`.
std::string zoomable(const std::string& id, const std::string& back, const std::string& uri, const std::string& alt,
                     const std::string& caption) {
  return "<figure class='shot' id='" + id + "'><a class='close' href='#" + back + "'>close &#x2715;</a><a href='#" +
         id + "' title='enlarge'><img alt='" + htmlEscape(alt) + "' src='" + uri + "'></a><figcaption>" +
         htmlEscape(caption) + " <span class='hint'>(click to enlarge)</span></figcaption></figure>";
}

/// A compact horizontal bar chart as inline SVG: one bar per label, values in mm.
std::string barChart(const std::string& id, const std::string& title, const std::vector<std::string>& labels,
                     const std::vector<double>& values, const std::vector<bool>& highlight, double reference = 0.0,
                     const std::string& reference_label = "expected") {
  if (values.empty()) return "<p>" + htmlEscape(title) + ": none.</p>";
  const double vmax = std::max(reference, *std::max_element(values.begin(), values.end()));
  const double top = vmax > 0 ? vmax * 1.1 : 1.0;
  const int bar = 14, gap = 4, left = 70, width = 380;
  const int height = static_cast<int>(values.size()) * (bar + gap) + 30;
  std::ostringstream svg;
  svg << "<figure id='" << id << "'><figcaption>" << htmlEscape(title) << "</figcaption><svg viewBox='0 0 "
      << left + width + 80 << ' ' << height << "' width='" << left + width + 80 << "' role='img'>";
  for (std::size_t i = 0; i < values.size(); ++i) {
    const int y = static_cast<int>(i) * (bar + gap) + 4;
    const double w = std::max(0.0, values[i]) / top * width;
    svg << "<text x='" << left - 6 << "' y='" << y + bar - 3 << "' text-anchor='end' class='ax'>"
        << htmlEscape(labels[i]) << "</text>";
    svg << "<rect x='" << left << "' y='" << y << "' width='" << f(w, 1) << "' height='" << bar << "' fill='"
        << (highlight.size() > i && highlight[i] ? "#d9534f" : "#4a7fb5") << "'/>";
    svg << "<text x='" << left + static_cast<int>(w) + 4 << "' y='" << y + bar - 3 << "' class='ax'>" << f(values[i])
        << "</text>";
  }
  if (reference > 0) {
    const double x = left + reference / top * width;
    svg << "<line x1='" << f(x, 1) << "' y1='0' x2='" << f(x, 1) << "' y2='" << height - 20
        << "' stroke='#888' stroke-dasharray='4 3'/><text x='" << f(x, 1) << "' y='" << height - 6
        << "' class='ax' text-anchor='middle'>" << htmlEscape(reference_label) << ' ' << f(reference) << "</text>";
  }
  svg << "</svg></figure>";
  return svg.str();
}

/// The verdict banner.
std::string verdictSection(const Verdict& v) {
  std::ostringstream h;
  h << "<section id='verdict' class='verdict v-" << verdictStateName(v.state) << "'><p class='big'>"
    << verdictLabel(v.state) << "</p><p>" << htmlEscape(v.reason) << "</p>";
  if (v.tolerance_mm > 0) {
    h << "<p>Tolerance on each check's error: " << f(v.tolerance_mm) << " mm (" << htmlEscape(v.tolerance_rule)
      << ").</p>";
  }
  h << "</section>";
  return h.str();
}

/// The result: transform, uncertainty, check summary, warnings.
std::string summarySection(const CalibrationRun& run) {
  std::ostringstream h;
  h << "<section id='summary' class='card " << (run.ok ? "ok" : "fail") << "'><h2>"
    << (run.ok ? "Calibrated" : "Failed") << "</h2>";
  if (!run.ok) h << "<p><strong>error:</strong> " << htmlEscape(run.error) << "</p>";
  if (run.solve && run.solve->ok()) {
    const auto& s = *run.solve;
    const Eigen::Quaterniond q = quaternion(s.tool_R_sensor);
    h << (run.dataset.mounting == Mounting::eye_to_hand ? "<p>base_T_sensor (p_base = R p_sensor + t, mm)"
                                                        : "<p>tool_T_sensor (p_tool = R p_sensor + t, mm)");
    if (s.best_effort) h << " — <strong class='warn'>BEST EFFORT: the contacts disagree</strong>";
    h << "</p><div class='scroll'><table><tr><th colspan='3'>R</th><th>t (mm)</th></tr>";
    for (int i = 0; i < 3; ++i) {
      h << "<tr>";
      for (int j = 0; j < 3; ++j) h << "<td>" << f(s.tool_R_sensor(i, j), 9) << "</td>";
      h << "<td><strong>" << f(s.tool_t_sensor_mm(i)) << "</strong></td></tr>";
    }
    h << "</table></div><p>quaternion xyzw: "
      << fmt::format("[{:.9f}, {:.9f}, {:.9f}, {:.9f}]", q.x(), q.y(), q.z(), q.w()) << "</p>";
    if (s.uncertainty) {
      h << "<p>uncertainty (1 sigma): rotation " << f(s.uncertainty->rotation_deg) << " deg, translation "
        << fmt::format("[{:.4f}, {:.4f}, {:.4f}]", s.uncertainty->translation_mm.x(), s.uncertainty->translation_mm.y(),
                       s.uncertainty->translation_mm.z())
        << " mm</p>";
    }
    if (!s.checks.empty()) {
      h << "<p>checks: mean " << f(s.check_mean_mm) << " mm, max " << f(s.check_max_mm) << " mm over "
        << s.checks.size() << " (expected " << f(s.check_expected_mm) << " mm)</p>";
    }
  }
  if (!run.warnings.empty()) {
    h << "<h3>Warnings</h3><ul>";
    for (const auto& w : run.warnings) h << "<li class='warn'>" << htmlEscape(w) << "</li>";
    h << "</ul>";
  }
  h << "</section>";
  return h.str();
}

/// Each check's error per base axis against its predicted 1 sigma (dark band) and 3 sigma
/// (light band), the tolerance dotted; then the table of measured and predicted positions.
std::string checksSection(const CalibrationRun& run, const Verdict& v) {
  std::ostringstream h;
  h << "<section id='checks'><h2>Checks</h2>";
  if (!run.solve || run.solve->checks.empty()) {
    h << "<p>No checks in this dataset: nothing measures the calibration's accuracy. Touch a few markers and list "
         "them as <code>checks:</code> in dataset.yaml.</p></section>";
    return h.str();
  }
  const auto& s = *run.solve;
  const auto seen = seenChecks(s);
  // Per axis, the error expected against a touch: the prediction's sigma and the touch's noise
  // (expected_error_mm^2 = sum of the prediction's variances + 3 touch variances).
  auto expectedSigma = [](const calib::CheckResult& c) {
    const double touch_sq =
        std::max(0.0, (c.expected_error_mm * c.expected_error_mm - c.predicted_sigma_mm.squaredNorm()) / 3.0);
    return Eigen::Vector3d((c.predicted_sigma_mm.cwiseAbs2().array() + touch_sq).sqrt());
  };
  double range = v.tolerance_mm;
  for (const auto* c : seen) {
    range = std::max({range, c->error_mm.cwiseAbs().maxCoeff(), 3 * expectedSigma(*c).maxCoeff()});
  }
  range = niceCeil(range * 1.05);
  const int label_w = 64, panel = 170, gap = 24, row_h = 22, top = 26;
  const int width = label_w + 3 * panel + 2 * gap + 6, height = top + static_cast<int>(seen.size()) * row_h + 24;
  auto xOf = [&](int axis, double value) {
    return label_w + axis * (panel + gap) + panel / 2.0 + value / range * (panel / 2.0);
  };
  h << "<figure id='checks-axes'><figcaption>Check error per base axis, predicted - touched (mm); bands: the "
       "expected error's 1 and 3 sigma (prediction and touch); dotted: the tolerance</figcaption><svg viewBox='0 0 "
    << width << ' ' << height << "' width='" << width << "' role='img'>";
  static const char* axis_names[] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    const double x0 = xOf(a, -range), x1 = xOf(a, range), xc = xOf(a, 0);
    h << "<text x='" << f(xc, 1) << "' y='12' class='lbl' text-anchor='middle'>" << axis_names[a] << "</text>"
      << "<line x1='" << f(xc, 1) << "' y1='" << top - 6 << "' x2='" << f(xc, 1) << "' y2='" << height - 20
      << "' stroke='#999'/><line x1='" << f(x0, 1) << "' y1='" << height - 20 << "' x2='" << f(x1, 1) << "' y2='"
      << height - 20 << "' stroke='#999'/>";
    for (const double t : {-range, 0.0, range}) {
      h << "<text x='" << f(xOf(a, t), 1) << "' y='" << height - 6 << "' class='ax' text-anchor='"
        << (t < 0 ? "start" : t > 0 ? "end" : "middle") << "'>" << (t == 0 ? std::string("0") : fmt::format("{:+g}", t))
        << "</text>";
    }
    if (v.tolerance_mm > 0 && v.tolerance_mm <= range) {
      for (const double t : {-v.tolerance_mm, v.tolerance_mm}) {
        h << "<line x1='" << f(xOf(a, t), 1) << "' y1='" << top - 6 << "' x2='" << f(xOf(a, t), 1) << "' y2='"
          << height - 20 << "' stroke='#c62828' stroke-dasharray='2 3'/>";
      }
    }
  }
  for (std::size_t i = 0; i < seen.size(); ++i) {
    const calib::CheckResult& c = *seen[i];
    const int y = top + static_cast<int>(i) * row_h;
    const std::string name = markerText(run.dataset.board, c.marker);
    const bool outside = v.tolerance_mm > 0 && c.error_norm_mm > v.tolerance_mm;
    h << "<text x='" << label_w - 6 << "' y='" << y + 14 << "' class='lbl' text-anchor='end'>" << htmlEscape(name)
      << "</text>";
    const Eigen::Vector3d expected = expectedSigma(c);
    for (int a = 0; a < 3; ++a) {
      const double sigma = expected(a);
      for (const double k : {3.0, 1.0}) {
        const double lo = xOf(a, std::max(-range, -k * sigma)), hi = xOf(a, std::min(range, k * sigma));
        h << "<rect x='" << f(lo, 1) << "' y='" << y + 4 << "' width='" << f(hi - lo, 1) << "' height='12' fill='"
          << (k > 1 ? "#dbe7f3" : "#a9c4e0") << "'/>";
      }
      const double e = std::clamp(c.error_mm(a), -range, range);
      h << "<circle cx='" << f(xOf(a, e), 1) << "' cy='" << y + 10 << "' r='4' fill='" << (outside ? "#c62828" : "#222")
        << "'><title>"
        << htmlEscape(fmt::format("marker {} {}: measured {:.4f}, predicted {:.4f}, error {:+.4f} mm, expected 1 "
                                  "sigma {:.4f} mm",
                                  name, axis_names[a], c.measured_mm(a), c.predicted_mm(a), c.error_mm(a), sigma))
        << "</title></circle>";
    }
  }
  h << "</svg></figure><div class='scroll'><table><tr><th class='l'>marker</th><th>measured x y z (mm)</th>"
       "<th>predicted x y z (mm)</th><th>error x y z (mm)</th><th>|error|</th><th>expected</th><th>verdict</th></tr>";
  auto xyz = [](const Eigen::Vector3d& p, bool sign = false) {
    return sign ? fmt::format("{:+.4f} {:+.4f} {:+.4f}", p.x(), p.y(), p.z())
                : fmt::format("{:.3f} {:.3f} {:.3f}", p.x(), p.y(), p.z());
  };
  for (const auto& c : s.checks) {
    h << "<tr><td class='l'>" << htmlEscape(markerText(run.dataset.board, c.marker)) << "</td>";
    if (c.captures == 0) {
      h << "<td colspan='6' class='l warn'>its marker is seen in no capture: not predicted</td></tr>";
      continue;
    }
    const bool outside = v.tolerance_mm > 0 && c.error_norm_mm > v.tolerance_mm;
    h << "<td class='n'>" << xyz(c.measured_mm) << "</td><td class='n'>" << xyz(c.predicted_mm) << "</td><td class='n'>"
      << xyz(c.error_mm, true)
      << "</td><td>" << f(c.error_norm_mm) << "</td><td>" << f(c.expected_error_mm) << "</td><td class='"
      << (v.tolerance_mm <= 0 ? "l'>-" : outside ? "bad'>outside" : "good'>within") << "</td></tr>";
  }
  h << "</table></div></section>";
  return h.str();
}

/// One capture: its annotated picture (enlarges on click), its residuals on the board, its figures.
std::string captureCard(const CalibrationRun& run, const CaptureResult& c, const std::vector<double>* residuals,
                        const std::set<std::pair<int, int>>& outliers, double vmax) {
  const Dataset& ds = run.dataset;
  const auto& spec = ds.captures[static_cast<std::size_t>(c.index)];
  const std::string card_id = "cap" + std::to_string(c.index);
  int used = 0;
  for (const auto& m : c.markers) used += m.valid() && !outliers.count({c.index, m.id}) ? 1 : 0;
  std::ostringstream h;
  h << "<div id='" << card_id << "' class='card " << (c.ok ? "ok" : "fail") << "'><h3>capture " << htmlEscape(c.id)
    << "</h3><p><code>" << htmlEscape(spec.source().string()) << "</code>";
  if (ds.mounting == Mounting::eye_in_hand) {
    h << ", robot " << fmt::format("[{:.3f}, {:.3f}, {:.3f}]", spec.robot_mm.x(), spec.robot_mm.y(), spec.robot_mm.z())
      << " mm";
  }
  h << "</p><div class='row'>";
  if (!c.thumbnail_jpeg.empty()) {
    h << zoomable(card_id + "-image", card_id, pictureUri(c.thumbnail_jpeg),
                  "capture " + c.id + " with the board region and the markers found",
                  "capture " + c.id + ": board region, markers and their indices, NaN holes (legend below the image)");
  }
  const int markers = std::max(ds.board.markerCount(), 1);
  std::vector<BoardCell> cells(static_cast<std::size_t>(markers));
  for (const auto& m : c.markers) {
    if (m.id < 0 || m.id >= markers) continue;
    BoardCell& bc = cells[static_cast<std::size_t>(m.id)];
    const double r = residuals ? (*residuals)[static_cast<std::size_t>(m.id)] : std::nan("");
    if (!m.valid()) {
      bc = {BoardCell::left_out, std::nan(""), std::string(toString(m.markerStatus()))};
    } else if (outliers.count({c.index, m.id})) {
      bc = {BoardCell::left_out, r, "outlier of the rotation fit"};
    } else if (std::isfinite(r)) {
      bc = {BoardCell::value, r, {}};
    } else {
      bc = {BoardCell::left_out, std::nan(""), "seen in no other capture"};
    }
  }
  h << boardMap(ds.board, cells, vmax, card_id + "-residuals",
                "Residual on the board: distance of each marker's base position from its mean over the captures (mm)")
    << "</div>";
  h << "<div class='scroll'><table><tr><th>size</th><th>valid</th><th>board without depth</th><th>plane RMS (mm)</th>"
       "<th>markers found</th><th>used</th><th>left out</th><th>seconds</th></tr><tr><td>"
    << c.width << " x " << c.height << "</td><td>" << fmt::format("{:.1f}%", 100 * c.valid_ratio) << "</td><td>"
    << fmt::format("{:.0f}%", 100 * c.board_area_no_depth_share) << "</td><td>" << f(c.plane_rms_mm) << "</td><td>"
    << c.markers_found << " / " << c.markers_expected << "</td><td>" << used
    << "</td><td>" << c.markers_found - used << "</td><td>" << f(c.seconds, 3) << "</td></tr></table></div>";
  if (!c.ok) h << "<p><strong>error:</strong> " << htmlEscape(c.error) << "</p>";
  for (const auto& u : c.unusable) h << "<p class='warn'>" << htmlEscape(u) << "</p>";
  for (const auto& w : c.warnings) h << "<p class='warn'>" << htmlEscape(w) << "</p>";
  h << "</div>";
  return h.str();
}

/// Every capture's card: pictures and residual maps on one colour scale.
std::string capturesSection(const CalibrationRun& run, const std::set<std::pair<int, int>>& outliers) {
  std::vector<std::vector<double>> residuals;
  double top = 0.0;
  if (run.solve && run.solve->ok()) {
    residuals = captureResiduals(run, outliers);
    for (std::size_t k = 0; k < residuals.size(); ++k) {
      for (std::size_t i = 0; i < residuals[k].size(); ++i) {
        const double r = residuals[k][i];
        if (std::isfinite(r) && !outliers.count({run.captures[k].index, static_cast<int>(i)})) top = std::max(top, r);
      }
    }
  }
  const double vmax = niceCeil(top);
  std::ostringstream h;
  h << "<section id='captures'><h2>Captures</h2><p class='note'>Each map is the board as seen in the first capture "
       "([0, 0] top left); one colour scale for all captures. Hover a marker for its value.</p>";
  for (std::size_t k = 0; k < run.captures.size(); ++k) {
    h << captureCard(run, run.captures[k], residuals.empty() ? nullptr : &residuals[k], outliers, vmax);
  }
  h << "</section>";
  return h.str();
}

/// The robot's stops in base projected on axes (a0, a1): the moves from the first stop, the
/// principal directions of the stops (those that constrain the rotation solid), a scale bar.
std::string robotView(const CalibrationRun& run, int a0, int a1, const std::string& id, const std::string& caption) {
  const Dataset& ds = run.dataset;
  const calib::SolveResult* s = run.solve ? &*run.solve : nullptr;
  if (ds.captures.empty()) return {};
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& c : ds.captures) centre += c.robot_mm;
  centre /= static_cast<double>(ds.captures.size());
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> dirs;  // ends of each direction's segment
  if (s) {
    for (int j = 0; j < 3; ++j) {
      const double e = s->motion.extent_mm(j);
      if (e > 0.5) {
        dirs.emplace_back(centre - 0.5 * e * s->motion.directions.col(j), centre + 0.5 * e * s->motion.directions.col(j));
      }
    }
  }
  double lo0 = 1e300, hi0 = -1e300, lo1 = 1e300, hi1 = -1e300;
  auto grow = [&](const Eigen::Vector3d& p) {
    lo0 = std::min(lo0, p(a0)); hi0 = std::max(hi0, p(a0));
    lo1 = std::min(lo1, p(a1)); hi1 = std::max(hi1, p(a1));
  };
  for (const auto& c : ds.captures) grow(c.robot_mm);
  for (const auto& d : dirs) { grow(d.first); grow(d.second); }
  const double span = std::max({hi0 - lo0, hi1 - lo1, 10.0});
  const double s0 = std::max(hi0 - lo0, 0.3 * span), s1 = std::max(hi1 - lo1, 0.3 * span);
  const double c0 = (lo0 + hi0) / 2, c1 = (lo1 + hi1) / 2;
  const int width = 340, height = 260, pad = 40;
  const double scale = std::min((width - 2 * pad) / s0, (height - 2 * pad) / s1);
  auto px = [&](const Eigen::Vector3d& p) {
    return std::pair<double, double>{width / 2.0 + (p(a0) - c0) * scale, height / 2.0 - (p(a1) - c1) * scale};
  };
  static const char* names[] = {"X", "Y", "Z"};
  static const char* colours[] = {"#1565c0", "#2e7d32", "#ef6c00"};
  std::ostringstream svg;
  svg << "<figure id='" << id << "'><figcaption>" << htmlEscape(caption) << "</figcaption><svg viewBox='0 0 " << width
      << ' ' << height << "' width='" << width << "' role='img'><defs><marker id='" << id
      << "-arrow' viewBox='0 0 10 10' refX='9' refY='5' markerWidth='7' markerHeight='7' orient='auto'>"
      << "<path d='M0 0L10 5L0 10z' fill='#555'/></marker></defs>"
      << "<rect x='0.5' y='0.5' width='" << width - 1 << "' height='" << height - 1
      << "' fill='#fbfbfb' stroke='#ddd'/>";
  // Axis glyph, bottom left.
  svg << "<path d='M12 " << height - 12 << "h28M12 " << height - 12 << "v-28' stroke='#444' marker-end='url(#" << id
      << "-arrow)'/><text x='44' y='" << height - 9 << "' class='ax'>" << names[a0] << "</text><text x='8' y='"
      << height - 44 << "' class='ax'>" << names[a1] << "</text>";
  // Scale bar, bottom right.
  const double bar_mm = niceCeil(span / 4) / (niceCeil(span / 4) * scale > 110 ? 2 : 1);
  const double bar_px = bar_mm * scale;
  svg << "<path d='M" << f(width - 12 - bar_px, 1) << ' ' << height - 12 << "h" << f(bar_px, 1)
      << "' stroke='#222' stroke-width='2'/><text x='" << f(width - 12 - bar_px / 2, 1) << "' y='" << height - 17
      << "' class='ax' text-anchor='middle'>" << fmt::format("{:g} mm", bar_mm) << "</text>";
  for (std::size_t j = 0; j < dirs.size(); ++j) {
    const auto [x0, y0] = px(dirs[j].first);
    const auto [x1, y1] = px(dirs[j].second);
    const bool constrains = s && static_cast<int>(j) < s->motion.rank;
    svg << "<line x1='" << f(x0, 1) << "' y1='" << f(y0, 1) << "' x2='" << f(x1, 1) << "' y2='" << f(y1, 1)
        << "' stroke='" << colours[j] << "' stroke-width='" << (constrains ? 3 : 1.5) << "' opacity='0.55'"
        << (constrains ? "" : " stroke-dasharray='5 4'") << "><title>"
        << htmlEscape(fmt::format("direction {}: extent {:.1f} mm{}", j + 1, s->motion.extent_mm(static_cast<int>(j)),
                                  constrains ? ", constrains the rotation" : ", too short to constrain the rotation"))
        << "</title></line>";
  }
  const auto [fx, fy] = px(ds.captures.front().robot_mm);
  for (std::size_t k = 1; k < ds.captures.size(); ++k) {
    const auto [x, y] = px(ds.captures[k].robot_mm);
    const double len = std::hypot(x - fx, y - fy);
    if (len < 3) continue;  // a move along the viewing direction
    const double shorten = 6 / len;
    svg << "<line x1='" << f(fx, 1) << "' y1='" << f(fy, 1) << "' x2='" << f(x - (x - fx) * shorten, 1) << "' y2='"
        << f(y - (y - fy) * shorten, 1) << "' stroke='#555' marker-end='url(#" << id << "-arrow)'/>";
  }
  // Stops that fall on one point of this view share one label ("origin, y").
  std::vector<std::string> labels(ds.captures.size());
  for (std::size_t k = 0; k < ds.captures.size(); ++k) {
    const auto [x, y] = px(ds.captures[k].robot_mm);
    std::size_t first = k;
    for (std::size_t j = 0; j < k && first == k; ++j) {
      const auto [xj, yj] = px(ds.captures[j].robot_mm);
      if (std::hypot(x - xj, y - yj) < 8) first = j;
    }
    labels[first] += (labels[first].empty() ? "" : ", ") + ds.captures[k].id;
  }
  // Last stop first, so that the first (red) stays visible where other stops fall on it.
  for (std::size_t k = ds.captures.size(); k-- > 0;) {
    const auto& c = ds.captures[k];
    const auto [x, y] = px(c.robot_mm);
    svg << "<g><title>"
        << htmlEscape(fmt::format("capture '{}': robot [{:.3f}, {:.3f}, {:.3f}] mm", c.id, c.robot_mm.x(),
                                  c.robot_mm.y(), c.robot_mm.z()))
        << "</title><circle cx='" << f(x, 1) << "' cy='" << f(y, 1) << "' r='4.5' fill='" << (k == 0 ? "#c62828" : "#222")
        << "'/>";
    if (!labels[k].empty()) {
      const bool right = x > width * 0.6;  // labels of stops on the right end left of them
      svg << "<text x='" << f(right ? x - 7 : x + 7, 1) << "' y='" << f(y - 6, 1) << "' class='lbl' text-anchor='"
          << (right ? "end" : "start") << "'>" << htmlEscape(labels[k]) << "</text>";
    }
    svg << "</g>";
  }
  svg << "</svg></figure>";
  return svg.str();
}

/// eye_to_hand: no moves; each capture against the others, the board model, the touches' spread.
std::string fixedSensorSection(const CalibrationRun& run) {
  std::ostringstream h;
  h << "<section id='moves'><h2>Fixed sensor</h2><p class='note'>mounting: eye_to_hand: the sensor and the board stay "
       "put, so every capture must see the board in the same place; the touched markers tie the sensor to base.</p>";
  if (!run.eye_to_hand) return h.str() + "</section>";
  const calib::EyeToHandResult& e = *run.eye_to_hand;
  if (!e.captures.empty()) {
    h << "<div class='scroll'><table><tr><th class='l'>capture</th><th>markers</th><th>shift (mm)</th>"
         "<th>RMS per axis (mm)</th><th>in sigma</th><th class='l'>moved</th></tr>";
    for (const auto& c : e.captures) {
      h << "<tr><td class='l'>" << htmlEscape(run.dataset.captures[static_cast<std::size_t>(c.capture)].id) << "</td><td>"
        << c.markers << "</td><td>" << fmt::format("[{:+.4f}, {:+.4f}, {:+.4f}]", c.shift_mm.x(), c.shift_mm.y(), c.shift_mm.z())
        << "</td><td>" << f(c.rms_mm) << "</td><td>" << f(c.sigma, 1) << "</td><td class='l'>" << (c.moved ? "yes" : "no")
        << "</td></tr>";
    }
    h << "</table></div>";
  }
  if (e.board.fitted) {
    h << "<p>Board model over " << e.board.markers << " markers: pitch " << f(e.board.pitch_ratio, 5)
      << " x the declared, residual RMS " << f(e.board.residual_rms_mm) << " mm per axis, of which the markers' own "
      << "repeating deviation " << f(e.board.bias_sigma_mm) << " mm.</p>";
  }
  h << "<p>Touched markers' spread: condition number "
    << (std::isfinite(e.touch_condition) ? f(e.touch_condition, 2) : std::string("infinite (on one line)"))
    << "; touch noise used " << f(e.noise.contact.used_mm) << " mm (measured " << f(e.noise.contact.measured_mm)
    << " mm over " << e.noise.contact.dof << " degrees of freedom).</p></section>";
  return h.str();
}

/// The robot's stops (top and side views), the directions of the moves and the gantry's axes.
std::string movesSection(const CalibrationRun& run) {
  if (run.dataset.mounting == Mounting::eye_to_hand) return fixedSensorSection(run);
  std::ostringstream h;
  h << "<section id='moves'><h2>Robot moves</h2><div class='row'>"
    << robotView(run, 0, 1, "robot-xy", "Stops in base, top view (X right, Y up)")
    << robotView(run, 0, 2, "robot-xz", "Stops in base, side view (X right, Z up)") << "</div>"
    << "<p class='note'>Red: the first stop, arrows: the moves from it. Coloured lines: the principal directions of "
       "the stops over their extent; solid ones are long enough to constrain the rotation, dashed ones are not.</p>";
  if (run.solve) {
    const calib::MotionDiagnostics& m = run.solve->motion;
    h << "<div class='scroll'><table><tr><th class='l'>direction (base)</th><th>extent (mm)</th>"
         "<th class='l'>constrains the rotation</th></tr>";
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector3d d = m.directions.col(j);
      h << "<tr><td class='l'>" << fmt::format("[{:+.3f}, {:+.3f}, {:+.3f}]", d.x(), d.y(), d.z()) << "</td><td>"
        << f(m.extent_mm(j), 1) << "</td><td class='l'>" << (j < m.rank ? "yes" : "no") << "</td></tr>";
    }
    h << "</table></div><p>" << m.rank << " independent move direction" << (m.rank == 1 ? "" : "s")
      << " (2 are needed); predicted rotation 1 sigma about the weakest axis: "
      << (std::isfinite(m.rotation_sigma_deg) ? f(m.rotation_sigma_deg) + " deg" : std::string("unbounded"))
      << fmt::format(" (about [{:+.3f}, {:+.3f}, {:+.3f}] in base)", m.weakest_rotation_axis.x(),
                     m.weakest_rotation_axis.y(), m.weakest_rotation_axis.z())
      << ".</p>";
    if (!m.message.empty()) h << "<p class='warn'>" << htmlEscape(m.message) << "</p>";
    h << "<h3 id='gantry-axes'>Gantry axes</h3>";
    if (const auto& a = run.solve->axes) {
      h << "<div class='scroll'><table><tr><th class='l'></th><th>X</th><th>Y</th><th>Z</th></tr>"
        << "<tr><td class='l'>scale error (ppm)</td>";
      for (int i = 0; i < 3; ++i) {
        h << "<td>" << fmt::format("{:+.0f} &plusmn; {:.0f}", a->scale_error_ppm(i), a->scale_sigma_ppm(i)) << "</td>";
      }
      h << "</tr><tr><td class='l'>squareness (deg)</td>";
      static const char* pairs[] = {"X-Y ", "X-Z ", "Y-Z "};
      for (int i = 0; i < 3; ++i) {
        h << "<td>" << pairs[i]
          << fmt::format("{:+.4f} &plusmn; {:.4f}", a->squareness_deg(i), a->squareness_sigma_deg(i)) << "</td>";
      }
      h << "</tr></table></div><p class='note'>Measured from the moves (fit RMS " << f(a->fit_rms_mm)
        << " mm); " << (run.solve->axes_compensated ? "the result is corrected for them." : "not corrected (solve.compensate_axes=false).")
        << "</p>";
    } else {
      h << "<p class='note'>Not measured: the moves do not span three directions (add a move along Z).</p>";
    }
  }
  h << "</section>";
  return h.str();
}

/// Where the residuals of the whole solve are: per marker on the board, and the contacts.
std::string residualsSection(const CalibrationRun& run) {
  if (!run.solve) return {};
  const auto& s = *run.solve;
  const Dataset& ds = run.dataset;
  std::ostringstream h;
  h << "<section id='residuals'><h2>Residuals</h2><div class='row'>";
  const int markers = std::max(ds.board.markerCount(), 1);
  std::vector<BoardCell> cells(static_cast<std::size_t>(markers));
  double top = 0.0;
  const std::set<int> outlier_markers(s.outlier_markers.begin(), s.outlier_markers.end());
  for (const auto& m : s.displacement.markers) {
    if (m.marker < 0 || m.marker >= markers) continue;
    const bool outlier = outlier_markers.count(m.marker) > 0;
    cells[static_cast<std::size_t>(m.marker)] = {outlier ? BoardCell::left_out : BoardCell::value, m.rms_mm,
                                                 outlier ? "outlier in some capture" : ""};
    if (!outlier) top = std::max(top, m.rms_mm);
  }
  h << boardMap(ds.board, cells, niceCeil(top), "marker-rms",
                fmt::format("Displacement residual per marker, RMS over {} capture pairs (mm); overall RMS {:.4f} mm",
                            s.displacement.pairs.size(), s.displacement.rms_mm));
  std::vector<std::string> labels;
  std::vector<double> values;
  std::vector<bool> flagged;
  for (const auto& c : s.contacts) {
    labels.push_back(markerText(ds.board, c.marker));
    values.push_back(c.disagreement_mm);
    flagged.push_back(!c.inlier);
  }
  h << barChart("contacts", "Contact disagreement with the consensus translation (mm); red: outside the consensus",
                labels, values, flagged)
    << "</div></section>";
  return h.str();
}

/// The three rulers (docs/outputs.md): the sensor and the board against the robot's moves, and
/// what the solve did about them.
std::string scalesSection(const CalibrationRun& run) {
  const auto& sensor = run.solve ? run.solve->sensor_scale : std::nullopt;
  if (!sensor && !run.board_pitch) return {};
  std::ostringstream h;
  h << "<section id='scales'><h2>Rulers: robot, sensor, board</h2><table><tr><th>ruler</th><th>measured</th>"
       "<th>1 sigma</th><th>what it means</th></tr>";
  if (sensor) {
    const double pct = (sensor->sensor_vs_robot - 1.0) * 100.0;
    std::string meaning = run.solve->sensor_corrected
                              ? fmt::format("the sensor measures {:.2f} % {}; corrected{} (sensor_correction in "
                                            "calibration.yaml); uncorrected t would move by {:.2f} mm",
                                            std::abs(pct), pct < 0 ? "short" : "long",
                                            run.solve->sensor_correction_full ? " with the full stretch" : "",
                                            run.solve->uncorrected_translation_shift_mm)
                              : "within its noise of the robot's moves: not corrected";
    h << "<tr><td>sensor vs robot</td><td>" << fmt::format("{:.5f}", sensor->sensor_vs_robot) << "</td><td>"
      << fmt::format("{:.5f}", sensor->sigma) << "</td><td>" << htmlEscape(meaning) << "</td></tr>";
    if (sensor->full_measured) {
      h << "<tr><td>sensor stretch (principal)</td><td>"
        << fmt::format("{:.5f}, {:.5f}, {:.5f}", sensor->principal(0), sensor->principal(1), sensor->principal(2))
        << "</td><td>"
        << fmt::format("{:.5f}, {:.5f}, {:.5f}", sensor->principal_sigma(0), sensor->principal_sigma(1),
                       sensor->principal_sigma(2))
        << "</td><td>" << (sensor->anisotropic ? "differs by direction" : "the same in every direction")
        << "</td></tr>";
    }
  }
  if (run.board_pitch) {
    const auto& p = *run.board_pitch;
    const double declared =
        run.dataset.board.pattern == Pattern::charuco ? run.dataset.board.square_mm : run.dataset.board.spacing_mm;
    h << "<tr><td>board vs declared</td><td>" << fmt::format("{:.5f}", p.ratio) << "</td><td>"
      << fmt::format("{:.5f}", p.sigma) << "</td><td>"
      << htmlEscape(fmt::format("markers {:.3f} mm apart (declared {:g}); {}", p.ratio * declared, declared,
                                run.board_pitch_corrected ? "measured against the robot's moves"
                                                          : "in the sensor's own scale: print or sensor"))
      << "</td></tr>";
  }
  h << "</table></section>";
  return h.str();
}

}  // namespace

std::string reportHtml(const CalibrationRun& run) {
  const Dataset& ds = run.dataset;
  const Verdict verdict = runVerdict(run);
  const std::set<std::pair<int, int>> outliers = outlierObservations(run.solve);
  std::ostringstream h;
  h << "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
    << "<meta name='viewport' content='width=device-width, initial-scale=1'><title>gantrycal report: "
    << verdictLabel(verdict.state) << ", " << htmlEscape(ds.file.string()) << "</title><style>" << kReportCss
    << "</style></head><body>";
  h << "<h1>gantrycal calibration report</h1><p>Dataset: <code>" << htmlEscape(ds.file.string()) << "</code></p>";
  h << verdictSection(verdict);
  h << "<nav><a href='#summary'>Result</a><a href='#checks'>Checks</a><a href='#captures'>Captures</a>"
    << "<a href='#residuals'>Residuals</a><a href='#moves'>"
    << (ds.mounting == Mounting::eye_to_hand ? "Fixed sensor" : "Robot moves") << "</a><a href='#config'>Configuration</a></nav>";
  h << summarySection(run) << checksSection(run, verdict) << capturesSection(run, outliers) << residualsSection(run)
    << movesSection(run) << scalesSection(run);
  h << "<section id='config'><h2>Pipeline configuration used</h2><pre>" << htmlEscape(run.config.toYaml()) << "</pre>";
  h << "<p>Timings (s): ";
  for (const auto& [k, v] : run.timings_s) h << htmlEscape(k) << " " << f(v, 3) << "; ";
  h << "</p></section></body></html>\n";
  return h.str();
}

}  // namespace gantrycal::pipeline
