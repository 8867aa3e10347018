// report.html (docs/outputs.md): one self-contained page — the verdict, the result, the checks,
// every capture, the residuals, the robot's moves, the rulers and the configuration. Its figures
// are drawn by report_figures.cpp, its stylesheet is report.css (embedded at build time).
#include <gantrycal/pipeline/report.h>

#include <gantrycal/pipeline/refusal.h>

#include "report_common.h"
#include "report_figures.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <utility>
#include <sstream>

namespace gantrycal::pipeline {

/// report.css as text: generated from pipeline/src/report.css when the library is built
/// (pipeline/CMakeLists.txt, cmake/GantrycalEmbedStylesheet.cmake).
extern const char kReportCss[];

using reporting::barChart;
using reporting::BoardCell;
using reporting::boardMap;
using reporting::checksAxesFigure;
using reporting::fixed;
using reporting::markerText;
using reporting::movesOf;
using reporting::niceCeil;
using reporting::outlierObservations;
using reporting::quaternion;
using reporting::robotView;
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

/// Each valid marker's residual in each capture, mm: |b_km - mean_k b_km| of its base position
/// b_km = robot_k + base_R_tool R C p_km (t cancels out; C the sensor's correction when the solve
/// made one), the mean over the captures where it is not an outlier. NaN where there is none
/// (seen once, or not valid).
std::vector<std::vector<double>> captureResiduals(const CalibrationRun& run,
                                                  const std::set<std::pair<int, int>>& outliers) {
  const Dataset& ds = run.dataset;
  const int markers = std::max(ds.board.markerCount(), 1);
  const calib::Calibration& s = *run.calibration();
  const Eigen::Matrix3d r = ds.base_R_tool * s.rotation *
                            (s.sensor_correction.applied ? s.sensor_correction.matrix : Eigen::Matrix3d::Identity());
  std::vector<Eigen::Vector3d> sum(static_cast<std::size_t>(markers), Eigen::Vector3d::Zero());
  std::vector<int> count(static_cast<std::size_t>(markers), 0);
  std::vector<std::vector<std::pair<int, Eigen::Vector3d>>> base(run.captures.size());
  for (std::size_t k = 0; k < run.captures.size(); ++k) {
    const CaptureResult& c = run.captures[k];
    const CaptureSpec& spec = ds.captures[static_cast<std::size_t>(c.index)];
    const Eigen::Vector3d robot = spec.robot_mm;
    // A sensor after C: its pose at the capture's C angle (sensor_after_c.h (1)).
    const std::optional<Eigen::Isometry3d> turned =
        run.after_c && run.after_c->ok() ? std::optional<Eigen::Isometry3d>(run.after_c->baseOffsetSensorAt(spec.c_deg.value_or(0.0)))
                                         : std::nullopt;
    for (const auto& m : c.markers) {
      if (!m.valid() || m.id < 0 || m.id >= markers) continue;
      const Eigen::Vector3d p(m.x, m.y, m.z);
      const Eigen::Vector3d b = robot + (turned ? Eigen::Vector3d(*turned * p) : Eigen::Vector3d(r * p));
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

/// The verdict banner.
std::string verdictSection(const Verdict& v) {
  std::ostringstream h;
  h << "<section id='verdict' class='verdict v-" << verdictStateName(v.state) << "'><p class='big'>"
    << verdictLabel(v.state) << "</p><p>" << htmlEscape(v.reason) << "</p>";
  if (v.tolerance_mm > 0) {
    h << "<p>Tolerance on each check's error: " << fixed(v.tolerance_mm) << " mm (" << htmlEscape(v.tolerance_rule)
      << ").</p>";
  }
  for (const auto& [label, items] :
       {std::pair{"Also verified: ", &v.verified}, std::pair{"Not verified: ", &v.not_verified}}) {
    for (const std::string& item : *items) h << "<p class='scope'>" << label << htmlEscape(item) << ".</p>";
  }
  h << "</section>";
  return h.str();
}

/// The captures a failed run blames, marked on the refusal page and linked from its banner: the
/// one its message starts with ("capture 'x': ...", the runner's and the stages' refusals), else
/// those the solve's refusal concerns (calib::Concerns). Others the message names only as
/// references ("from capture 'origin'") are not.
std::set<int> blamedCaptures(const CalibrationRun& run) {
  std::set<int> blamed;
  if (run.ok) return blamed;
  const std::string prefix = "capture '";
  if (run.error.rfind(prefix, 0) == 0) {
    const std::size_t end = run.error.find("': ", prefix.size());
    const std::string id = end == std::string::npos ? std::string() : run.error.substr(prefix.size(), end - prefix.size());
    for (const auto& c : run.captures) {
      if (c.id == id) blamed.insert(c.index);
    }
    return blamed;
  }
  const calib::Calibration* solve = run.calibration();
  if (solve && !solve->ok() && run.refusal == refusalOf(solve->status)) {
    blamed.insert(solve->concerns.captures.begin(), solve->concerns.captures.end());
  }
  return blamed;
}

/// A failed run's banner: the refusal with its code, the cause and what to do (the message), and
/// that nothing below is a result (issue 26).
std::string refusalSection(const CalibrationRun& run) {
  const RefusalCode* code = findRefusal(run.refusal);
  const std::string name = code ? code->code : "internal_error";
  std::ostringstream h;
  h << "<section id='refusal' class='verdict v-fail'><p class='big'>REFUSED</p><p>Exit " << run.exit_code
    << ", refusal <code>" << htmlEscape(name) << "</code>" << (code ? std::string(": ") + htmlEscape(code->what) : "")
    << " (docs/refusals.md#" << htmlEscape(name) << ": how to confirm it and the fix).</p><p><strong>error:</strong> "
    << htmlEscape(run.error) << "</p>";
  std::string named;
  const std::set<int> blamed = blamedCaptures(run);
  for (const auto& c : run.captures) {
    if (blamed.count(c.index)) {
      named += std::string(named.empty() ? "" : ", ") + "<a href='#cap" + std::to_string(c.index) + "'>capture " +
               htmlEscape(c.id) + "</a>";
    }
  }
  if (!named.empty()) h << "<p>Named by the refusal, marked below: " << named << ".</p>";
  h << "<p class='scope'>No calibration.yaml was written and nothing on this page is a "
    << "calibration: the pictures and tables below show what the run saw up to the refusal.</p></section>";
  if (!run.warnings.empty()) {
    h << "<section id='summary' class='card fail'><h2>Warnings</h2><ul>";
    for (const auto& w : run.warnings) h << "<li class='warn'>" << htmlEscape(w) << "</li>";
    h << "</ul></section>";
  }
  return h.str();
}

/// The result: transform, uncertainty, check summary, warnings.
std::string summarySection(const CalibrationRun& run) {
  std::ostringstream h;
  h << "<section id='summary' class='card " << (run.ok ? "ok" : "fail") << "'><h2>"
    << (run.ok ? "Calibrated" : "Failed") << "</h2>";
  if (!run.ok) h << "<p><strong>error:</strong> " << htmlEscape(run.error) << "</p>";
  if (run.calibration() && run.calibration()->ok()) {
    const calib::Calibration& s = *run.calibration();
    const Eigen::Quaterniond q = quaternion(s.rotation);
    h << (run.dataset.mounting == Mounting::eye_to_hand ? "<p>base_T_sensor (p_base = R p_sensor + t, mm)"
                                                        : "<p>tool_T_sensor (p_tool = R p_sensor + t, mm)");
    if (run.after_c) h << " at C = 0, the sensor turning with the tool about the <a href='#c-axis'>C axis</a>";
    if (s.best_effort) h << " — <strong class='warn'>BEST EFFORT: the contacts disagree</strong>";
    h << "</p><div class='scroll'><table><tr><th colspan='3'>R</th><th>t (mm)</th></tr>";
    for (int i = 0; i < 3; ++i) {
      h << "<tr>";
      for (int j = 0; j < 3; ++j) h << "<td>" << fixed(s.rotation(i, j), 9) << "</td>";
      h << "<td><strong>" << fixed(s.translation_mm(i)) << "</strong></td></tr>";
    }
    h << "</table></div><p>quaternion xyzw: "
      << fmt::format("[{:.9f}, {:.9f}, {:.9f}, {:.9f}]", q.x(), q.y(), q.z(), q.w()) << "</p>";
    if (s.uncertainty) {
      h << "<p>uncertainty (1 sigma): rotation " << fixed(s.uncertainty->rotation_deg) << " deg, translation "
        << fmt::format("[{:.4f}, {:.4f}, {:.4f}]", s.uncertainty->translation_mm.x(), s.uncertainty->translation_mm.y(),
                       s.uncertainty->translation_mm.z())
        << " mm</p>";
    }
    if (!s.checks.empty()) {
      h << "<p>checks: mean " << fixed(s.check_mean_mm) << " mm, max " << fixed(s.check_max_mm) << " mm over "
        << s.checks.size() << " (expected " << fixed(s.check_expected_mm) << " mm)</p>";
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

/// The checks: each one's error per base axis against its expected error (checks-axes), then the
/// table of measured and predicted positions.
std::string checksSection(const CalibrationRun& run, const Verdict& v) {
  std::ostringstream h;
  h << "<section id='checks'><h2>Checks</h2>";
  if (!run.ok && run.calibration() && !run.calibration()->checks.empty()) {
    h << "<p class='warn'>Against the refused solve: what disagrees, not a result to use.</p>";
  }
  if (!run.calibration() || run.calibration()->checks.empty()) {
    h << "<p>No checks in this dataset: nothing measures the calibration's accuracy. Touch a few markers and list "
         "them as <code>checks:</code> in dataset.yaml.</p></section>";
    return h.str();
  }
  const calib::Calibration& s = *run.calibration();
  h << checksAxesFigure(run, v, seenChecks(s));
  h << "<div class='scroll'><table><tr><th class='l'>marker</th><th>measured x y z (mm)</th>"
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
      << "</td><td>" << fixed(c.error_norm_mm) << "</td><td>" << fixed(c.expected_error_mm) << "</td><td class='"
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
  const bool named = blamedCaptures(run).count(c.index) > 0;
  h << "<div id='" << card_id << "' class='card " << (c.ok && !named ? "ok" : "fail") << (named ? " named" : "")
    << "'><h3>capture " << htmlEscape(c.id) << (named ? " <span class='badge'>named by the refusal</span>" : "")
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
  if (residuals) {
    h << boardMap(ds.board, cells, vmax, card_id + "-residuals",
                  "Residual on the board: distance of each marker's base position from its mean over the captures (mm)");
  }
  h << "</div>";
  h << "<div class='scroll'><table><tr><th>size</th><th>valid</th><th>board without depth</th><th>plane RMS (mm)</th>"
       "<th>markers found</th><th>used</th><th>left out</th><th>seconds</th></tr><tr><td>"
    << c.width << " x " << c.height << "</td><td>" << fmt::format("{:.1f}%", 100 * c.valid_ratio) << "</td><td>"
    << fmt::format("{:.0f}%", 100 * c.board_area_no_depth_share) << "</td><td>" << fixed(c.plane_rms_mm) << "</td><td>"
    << c.markers_found << " / " << c.markers_expected << "</td><td>" << used
    << "</td><td>" << c.markers_found - used << "</td><td>" << fixed(c.seconds, 3) << "</td></tr></table></div>";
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
  if (run.calibration() && run.calibration()->ok()) {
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
  h << "<section id='captures'><h2>Captures</h2><p class='note'>"
    << (residuals.empty() ? "What each capture showed: the board's region and the markers found, with their indices."
                          : "Each map is the board as seen in the first capture ([0, 0] top left); one colour scale "
                            "for all captures. Hover a marker for its value.")
    << "</p>";
  for (std::size_t k = 0; k < run.captures.size(); ++k) {
    h << captureCard(run, run.captures[k], residuals.empty() ? nullptr : &residuals[k], outliers, vmax);
  }
  h << "</section>";
  return h.str();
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
        << "</td><td>" << fixed(c.rms_mm) << "</td><td>" << fixed(c.sigma, 1) << "</td><td class='l'>" << (c.moved ? "yes" : "no")
        << "</td></tr>";
    }
    h << "</table></div>";
  }
  if (e.board.fitted) {
    h << "<p>Board model over " << e.board.markers << " markers: pitch " << fixed(e.board.pitch_ratio, 5)
      << " x the declared, residual RMS " << fixed(e.board.residual_rms_mm) << " mm per axis, of which the markers' own "
      << "repeating deviation " << fixed(e.board.bias_sigma_mm) << " mm.</p>";
  }
  h << "<p>Touched markers' spread: condition number "
    << (std::isfinite(e.touch_condition) ? fixed(e.touch_condition, 2) : std::string("infinite (on one line)"))
    << "; touch noise used " << fixed(e.noise.contact.used_mm) << " mm (measured " << fixed(e.noise.contact.measured_mm)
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
  if (run.eye_in_hand) {
    const calib::MotionDiagnostics& m = run.eye_in_hand->motion;
    h << "<div class='scroll'><table><tr><th class='l'>direction (base)</th><th>extent (mm)</th>"
         "<th class='l'>constrains the rotation</th></tr>";
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector3d d = m.directions.col(j);
      h << "<tr><td class='l'>" << fmt::format("[{:+.3f}, {:+.3f}, {:+.3f}]", d.x(), d.y(), d.z()) << "</td><td>"
        << fixed(m.extent_mm(j), 1) << "</td><td class='l'>" << (j < m.rank ? "yes" : "no") << "</td></tr>";
    }
    h << "</table></div><p>" << m.rank << " independent move direction" << (m.rank == 1 ? "" : "s")
      << " (2 are needed); predicted rotation 1 sigma about the weakest axis: "
      << (std::isfinite(m.rotation_sigma_deg) ? fixed(m.rotation_sigma_deg) + " deg" : std::string("unbounded"))
      << fmt::format(" (about [{:+.3f}, {:+.3f}, {:+.3f}] in base)", m.weakest_rotation_axis.x(),
                     m.weakest_rotation_axis.y(), m.weakest_rotation_axis.z())
      << ".</p>";
    if (!m.message.empty()) h << "<p class='warn'>" << htmlEscape(m.message) << "</p>";
    h << "<h3 id='gantry-axes'>Gantry axes</h3>";
    if (const auto& a = run.eye_in_hand->axes) {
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
      h << "</tr></table></div><p class='note'>Measured from the moves (fit RMS " << fixed(a->fit_rms_mm)
        << " mm); " << (run.eye_in_hand->axes_compensated ? "the result is corrected for them." : "not corrected (solve.compensate_axes=false).")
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
  if (!run.calibration()) return {};
  const calib::Calibration& s = *run.calibration();
  const calib::SolveResult& moves = movesOf(run);
  const Dataset& ds = run.dataset;
  std::ostringstream h;
  h << "<section id='residuals'><h2>Residuals</h2><div class='row'>";
  if (run.after_c) {
    // The sensor after C: each capture against the whole fit at its C angle (sensor_after_c.h (1)).
    const calib::SensorAfterCResult& r = *run.after_c;
    std::vector<std::string> ids;
    std::vector<double> rms;
    std::vector<bool> worst;
    for (std::size_t k = 0; k < r.capture_rms_mm.size() && k < ds.captures.size(); ++k) {
      ids.push_back(fmt::format("{} ({:g} deg)", ds.captures[k].id, ds.captures[k].c_deg.value_or(0.0)));
      rms.push_back(r.capture_rms_mm[k]);
      worst.push_back(!r.ok() && r.concerns.captures == std::vector<int>{static_cast<int>(k)});
    }
    h << barChart("capture-rms",
                  fmt::format("Per capture (at its C angle): its markers' residual RMS against the fit (mm); overall "
                              "RMS {:.4f} mm; red: the capture the refusal names",
                              r.rms_mm),
                  ids, rms, worst);
  } else {
    const int markers = std::max(ds.board.markerCount(), 1);
    std::vector<BoardCell> cells(static_cast<std::size_t>(markers));
    double top = 0.0;
    const std::set<int> outlier_markers(moves.outlier_markers.begin(), moves.outlier_markers.end());
    for (const auto& m : moves.displacement.markers) {
      if (m.marker < 0 || m.marker >= markers) continue;
      const bool outlier = outlier_markers.count(m.marker) > 0;
      cells[static_cast<std::size_t>(m.marker)] = {outlier ? BoardCell::left_out : BoardCell::value, m.rms_mm,
                                                   outlier ? "outlier in some capture" : ""};
      if (!outlier) top = std::max(top, m.rms_mm);
    }
    h << boardMap(ds.board, cells, niceCeil(top), "marker-rms",
                  fmt::format("Displacement residual per marker, RMS over {} capture pairs (mm); overall RMS {:.4f} mm",
                              moves.displacement.pairs.size(), moves.displacement.rms_mm));
  }
  std::vector<std::string> labels;
  std::vector<double> values;
  std::vector<bool> flagged;
  for (const auto& c : s.contacts) {
    labels.push_back(markerText(ds.board, c.marker));
    values.push_back(c.disagreement_mm);
    flagged.push_back(!c.inlier);
  }
  h << barChart("contacts",
                run.after_c ? "Contact residual against the fit at its C angle (mm); red: left out"
                            : "Contact disagreement with the consensus translation (mm); red: outside the consensus",
                labels, values, flagged)
    << "</div></section>";
  return h.str();
}

/// The three rulers (docs/outputs.md): the sensor and the board against the robot's moves, and
/// what the solve did about them.
std::string scalesSection(const CalibrationRun& run) {
  const auto& sensor = run.eye_in_hand ? run.eye_in_hand->sensor_scale : std::nullopt;
  if (!sensor && !run.board_pitch) return {};
  std::ostringstream h;
  h << "<section id='scales'><h2>Rulers: robot, sensor, board</h2><table><tr><th>ruler</th><th>measured</th>"
       "<th>1 sigma</th><th>what it means</th></tr>";
  if (sensor) {
    const double pct = (sensor->sensor_vs_robot - 1.0) * 100.0;
    const calib::SensorCorrection& correction = run.eye_in_hand->sensor_correction;
    std::string meaning = correction.applied
                              ? fmt::format("the sensor measures {:.2f} % {}; corrected{} (sensor_correction in "
                                            "calibration.yaml); uncorrected t would move by {:.2f} mm",
                                            std::abs(pct), pct < 0 ? "short" : "long",
                                            correction.full ? " with the full stretch" : "",
                                            correction.uncorrected_translation_shift_mm)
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

/// The C axis the contacts measured (sensor before C), or the sensor's turns and the touches (after
/// C; docs/dataset-format.md, "A C axis").
std::string cAxisSection(const CalibrationRun& run) {
  if (!run.c_axis || !run.c_axis->ok()) return {};
  const calib::ToolAxisResult& a = *run.c_axis;
  const calib::SensorAfterCResult* after = run.after_c ? &*run.after_c : nullptr;
  std::ostringstream h;
  h << "<section id='c-axis'><h2>C axis</h2><p>";
  if (after) {
    h << "The sensor turns with the tool: the captures at " << after->angles.size() << " C angles (turns up to "
      << fmt::format("{:.0f}", after->span_deg) << " deg apart; residual RMS " << fmt::format("{:.3f}", after->rms_mm)
      << " mm) give the rotation, the axis and the sensor's position across it, the touches at their own angles "
      << "the rest; tool_T_sensor is the sensor's pose at C = 0.</p>";
  } else {
    h << "Fitted to " << a.angles << " C angles over " << fmt::format("{:.0f}", a.span_deg)
      << " deg of the turn (residual RMS " << fmt::format("{:.3f}", a.rms_mm)
      << " mm); every contact and check was moved to where the TCP stood at its angle.</p>";
  }
  h << "<table><tr><th class='l'>quantity</th><th>measured</th><th>1 sigma</th><th class='l'>what it means</th></tr>";
  auto row = [&](const char* name, const std::string& value, const std::string& sigma, const std::string& meaning) {
    h << "<tr><td class='l'>" << name << "</td><td class='n'>" << htmlEscape(value) << "</td><td>" << htmlEscape(sigma)
      << "</td><td class='l'>" << htmlEscape(meaning) << "</td></tr>";
  };
  row("tilt", fmt::format("{:.3f} deg", a.tilt_deg), fmt::format("{:.3f} deg", a.tilt_sigma_deg),
      fmt::format("against base +Z, leaning towards {:.0f} deg from base +X", a.tilt_azimuth_deg));
  row("TCP offset", fmt::format("[{:.3f}, {:.3f}, {:.3f}] mm", a.offset_mm.x(), a.offset_mm.y(), a.offset_mm.z()),
      fmt::format("{:.3f} mm", a.offset_sigma_mm), "the TCP from the axis at C = 0, base");
  row("radius", fmt::format("{:.3f} mm", a.radius_mm), fmt::format("{:.3f} mm", a.radius_sigma_mm),
      fmt::format("the circle the TCP turns on: up to {:.3f} mm off at C = 180 deg uncorrected", 2.0 * a.radius_mm));
  row("encoder scale", fmt::format("{:.5f}", a.encoder_scale), fmt::format("{:.5f}", a.encoder_scale_sigma),
      a.encoder_scale < 0 ? "C counts the other way (clockwise seen from above)" : "the angle turned per degree read");
  if (after) {
    const Eigen::Vector3d& v = after->sensor_offset_from_axis_mm;
    row("sensor's radius", fmt::format("{:.3f} mm", after->sensor_radius_mm), "",
        fmt::format("the sensor frame's origin from the axis at C = 0: [{:.3f}, {:.3f}, {:.3f}] mm, base", v.x(), v.y(),
                    v.z()));
  }
  h << "</table>";
  if (after) {
    // The encoder check: per C angle, the turn the sensor saw against the reading.
    h << "<p>The encoder check: per C angle read, the turn the sensor saw from the first angle, and what it "
      << "differs by from the encoder scale times the reading (within its noise when the encoder reads true).</p>"
      << "<table><tr><th>C read</th><th>captures</th><th>turn seen</th><th>seen - scale x read</th></tr>";
    for (const calib::AngleRow& row_at : after->angles) {
      h << "<tr><td class='n'>" << fmt::format("{:.2f} deg", row_at.c_deg) << "</td><td class='n'>"
        << row_at.captures.size() << "</td><td class='n'>" << fmt::format("{:.3f} deg", row_at.seen_turn_deg)
        << "</td><td class='n'>" << fmt::format("{:+.4f} deg", row_at.residual_deg) << "</td></tr>";
    }
    h << "</table>";
  }
  h << "</section>";
  return h.str();
}

}  // namespace

std::string reportHtml(const CalibrationRun& run) {
  const Dataset& ds = run.dataset;
  const Verdict verdict = runVerdict(run);
  const std::set<std::pair<int, int>> outliers = outlierObservations(run.eye_in_hand);
  std::ostringstream h;
  h << "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
    << "<meta name='viewport' content='width=device-width, initial-scale=1'><title>gantrycal report: "
    << (run.ok ? verdictLabel(verdict.state) : "REFUSED") << ", " << htmlEscape(ds.file.string()) << "</title><style>" << kReportCss
    << "</style></head><body>";
  h << "<h1>gantrycal calibration report</h1><p>Dataset: <code>" << htmlEscape(ds.file.string()) << "</code></p>";
  const std::string moves_link =
      std::string("<a href='#moves'>") + (ds.mounting == Mounting::eye_to_hand ? "Fixed sensor" : "Robot moves") + "</a>";
  if (!run.ok) {
    // A refusal: the cause on top, then what the run got to; no transform, no verdict, no rulers.
    // Only what the solve got to: checks predicted, contacts weighed, moves analysed.
    const calib::Calibration* s = run.calibration();
    const bool checked = s && !seenChecks(*s).empty();
    const bool weighed = s && !s->contacts.empty() &&
                         (!movesOf(run).displacement.markers.empty() || (run.after_c && !run.after_c->capture_rms_mm.empty()));
    const bool moved = s != nullptr;
    h << refusalSection(run) << "<nav><a href='#refusal'>Refusal</a>" << (checked ? "<a href='#checks'>Checks</a>" : "")
      << "<a href='#captures'>Captures</a>" << (weighed ? "<a href='#residuals'>Residuals</a>" : "")
      << (moved ? moves_link : "") << "<a href='#config'>Configuration</a></nav>";
    if (checked) h << checksSection(run, verdict);
    h << capturesSection(run, outliers);
    if (weighed) h << residualsSection(run);
    if (moved) h << movesSection(run);
  } else {
    h << verdictSection(verdict);
    h << "<nav><a href='#summary'>Result</a><a href='#checks'>Checks</a><a href='#captures'>Captures</a>"
      << "<a href='#residuals'>Residuals</a>" << moves_link
      << (run.c_axis && run.c_axis->ok() ? "<a href='#c-axis'>C axis</a>" : "") << "<a href='#config'>Configuration</a></nav>";
    h << summarySection(run) << checksSection(run, verdict) << capturesSection(run, outliers) << residualsSection(run)
      << movesSection(run) << scalesSection(run) << cAxisSection(run);
  }
  h << "<section id='config'><h2>Pipeline configuration used</h2><pre>" << htmlEscape(run.config.toYaml()) << "</pre>";
  h << "<p>Timings (s): ";
  for (const auto& [k, v] : run.timings_s) h << htmlEscape(k) << " " << fixed(v, 3) << "; ";
  h << "</p></section></body></html>\n";
  return h.str();
}

}  // namespace gantrycal::pipeline
