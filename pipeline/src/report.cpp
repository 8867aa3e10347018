// calibration.yaml, report.json and report.html.
#include <gantrycal/pipeline/report.h>

#include <gantrycal/pipeline/file_io.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <initializer_list>
#include <set>
#include <sstream>
#include <string_view>

namespace gantrycal::pipeline {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string isoNow() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

json vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

json mat(const Eigen::Matrix3d& m) {
  json out = json::array();
  for (int i = 0; i < 3; ++i) out.push_back(json::array({m(i, 0), m(i, 1), m(i, 2)}));
  return out;
}

json markerName(const Board& board, int index) {
  const MarkerRef ref = board.marker(index);
  if (ref.isId()) return ref.id;
  return json::array({ref.row, ref.col});
}

json finiteOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

Eigen::Quaterniond quaternion(const Eigen::Matrix3d& r) {
  Eigen::Quaterniond q(r);
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1.0;
  return q;
}

}  // namespace

namespace {

/// Writes `text` as a comment starting at column 35, where calibration.yaml has always put its
/// comments. `pending` counts what the emitter still owes the line before the comment (1: the
/// ':' of a key whose block value follows).
void alignedComment(YAML::Emitter& out, const std::string& text, std::size_t pending = 0) {
  constexpr std::size_t kColumn = 35;
  const std::string_view written(out.c_str(), out.size());
  const std::size_t newline = written.rfind('\n');
  const std::size_t column = written.size() - (newline == std::string_view::npos ? 0 : newline + 1) + pending;
  out.SetPreCommentIndent(column + 1 < kColumn ? kColumn - column : 1);
  out << YAML::Comment(text);
}

void emitRow(YAML::Emitter& out, std::initializer_list<double> values) {
  out << YAML::Flow << YAML::BeginSeq;
  for (const double v : values) out << v;
  out << YAML::EndSeq;
}

}  // namespace

std::string calibrationYaml(const CalibrationRun& run) {
  const calib::SolveResult& s = *run.solve;
  const Eigen::Matrix3d& r = s.tool_R_sensor;
  const Eigen::Vector3d& t = s.tool_t_sensor_mm;
  const Eigen::Quaterniond q = quaternion(r);
  YAML::Emitter out;
  out.SetDoublePrecision(12);
  out.SetNullFormat(YAML::LowerNull);
  out << YAML::BeginMap;
  out << YAML::Key << "format" << YAML::Value << "gantrycal-calibration/1";
  out << YAML::Key << "mounting" << YAML::Value << "eye_in_hand";
  out << YAML::Key << "transform" << YAML::Value << "tool_T_sensor";
  alignedComment(out, "p_tool = rotation * p_sensor + translation");
  out << YAML::Key << "units" << YAML::Value << "mm";
  out << YAML::Key << "rotation" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < 3; ++i) emitRow(out, {r(i, 0), r(i, 1), r(i, 2)});
  out << YAML::EndSeq;
  out << YAML::Key << "translation" << YAML::Value;
  emitRow(out, {t.x(), t.y(), t.z()});
  out << YAML::Key << "matrix" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < 3; ++i) emitRow(out, {r(i, 0), r(i, 1), r(i, 2), t(i)});
  out << YAML::Flow << YAML::BeginSeq << 0 << 0 << 0 << 1 << YAML::EndSeq << YAML::EndSeq;
  out << YAML::Key << "quaternion_xyzw" << YAML::Value;
  emitRow(out, {q.x(), q.y(), q.z(), q.w()});
  if (s.uncertainty) {
    out << YAML::Key << "uncertainty" << YAML::Value;
    alignedComment(out, "1 sigma, from the solve's own residuals", 1);
    out << YAML::BeginMap << YAML::Key << "rotation_deg" << YAML::Value << s.uncertainty->rotation_deg;
    out << YAML::Key << "translation_mm" << YAML::Value;
    emitRow(out, {s.uncertainty->translation_mm.x(), s.uncertainty->translation_mm.y(),
                  s.uncertainty->translation_mm.z()});
    out << YAML::EndMap;
  } else {
    out << YAML::Key << "uncertainty" << YAML::Value << YAML::Null;
    alignedComment(out, "not estimated by method '" + std::string(calib::methodName(s.method)) + "'");
  }
  if (s.best_effort) {
    out << YAML::Key << "best_effort" << YAML::Value << true;
    alignedComment(out, "the contacts disagree; see report.json");
  }
  out << YAML::Key << "dataset" << YAML::Value << YAML::DoubleQuoted
      << fs::absolute(run.dataset.file).lexically_normal().string();
  out << YAML::Key << "created" << YAML::Value << isoNow();
  out << YAML::EndMap;
  if (!out.good()) throw std::runtime_error("cannot write calibration.yaml: " + out.GetLastError());
  return std::string(out.c_str()) + "\n";
}

json capturesJson(const Dataset& ds, const std::vector<CaptureResult>& captures,
                  const std::optional<calib::SolveResult>& solve) {
  std::set<std::pair<int, int>> outliers;  // (capture, marker)
  if (solve) {
    for (const auto& o : solve->outlier_observations) outliers.insert({o.capture, o.marker});
  }
  json out = json::array();
  for (const auto& c : captures) {
    json markers = json::array();
    int used = 0;
    for (const auto& m : c.markers) {
      const bool is_used = m.valid() && !outliers.count({c.index, m.id});
      used += is_used ? 1 : 0;
      json entry = {{"marker", markerName(ds.board, m.id)},
                    {"uv", json::array({finiteOrNull(m.u), finiteOrNull(m.v)})},
                    {"sensor", json::array({finiteOrNull(m.x), finiteOrNull(m.y), finiteOrNull(m.z)})},
                    {"used", is_used},
                    {"status", std::string(toString(m.markerStatus()))}};
      if (m.valid() && !is_used) entry["status"] = "outlier";
      markers.push_back(entry);
    }
    json stages = json::object();
    for (const auto& s : c.stages) stages[s.stage] = {{"ok", s.ok}, {"seconds", s.seconds}};
    json cap = {{"id", c.id},
                {"ok", c.ok},
                {"markers_found", c.markers_found},
                {"markers_expected", c.markers_expected},
                {"markers_used", used},
                {"board_plane_rms_mm", c.plane_rms_mm},
                {"board_plane", {{"normal", vec(c.plane.normal)}, {"offset_mm", c.plane.offset_mm},
                                 {"inliers", c.plane_inliers}}},
                {"size", json::array({c.width, c.height})},
                {"valid_ratio", c.valid_ratio},
                {"depth_mm", json::array({c.depth_min_mm, c.depth_max_mm})},
                {"image", c.image_description},
                {"cloud_units", c.cloud_units},
                {"polarity", c.polarity ? std::string(toString(*c.polarity)) : std::string()},
                {"seconds", c.seconds},
                {"stages", stages},
                {"unusable", c.unusable},
                {"warnings", c.warnings},
                {"markers", markers}};
    if (!c.ok) cap["error"] = c.error;
    out.push_back(cap);
  }
  return out;
}

json reportJson(const CalibrationRun& run) {
  const Dataset& ds = run.dataset;
  json report = {{"format", "gantrycal-report/1"},
                 {"ok", run.ok},
                 {"exit_code", run.exit_code},
                 {"dataset", fs::absolute(ds.file).lexically_normal().string()},
                 {"created", isoNow()}};
  if (!run.ok) report["error"] = run.error;
  report["captures"] = capturesJson(ds, run.captures, run.solve);
  json warnings = run.warnings;
  report["warnings"] = warnings;
  json timings = json::object();
  for (const auto& [k, v] : run.timings_s) timings[k] = v;
  report["timings_s"] = timings;
  report["config"] = run.config.values();
  if (!run.solve) return report;

  const calib::SolveResult& s = *run.solve;
  report["solve"] = {{"status", calib::statusName(s.status)},
                     {"method", calib::methodName(s.method)},
                     {"message", s.message},
                     {"refined", s.refined},
                     {"best_effort", s.best_effort},
                     {"translation_redundant", s.translation_redundant},
                     {"axes_compensated", s.axes_compensated}};
  if (s.ok()) {
    report["calibration"] = {{"transform", "tool_T_sensor"},
                             {"rotation", mat(s.tool_R_sensor)},
                             {"translation", vec(s.tool_t_sensor_mm)}};
    const Eigen::Quaterniond q = quaternion(s.tool_R_sensor);
    report["calibration"]["quaternion_xyzw"] = json::array({q.x(), q.y(), q.z(), q.w()});
    if (s.uncertainty) {
      report["calibration"]["uncertainty"] = {{"rotation_deg", s.uncertainty->rotation_deg},
                                              {"rotation_axis_deg", vec(s.uncertainty->rotation_axis_deg)},
                                              {"translation_mm", vec(s.uncertainty->translation_mm)}};
    }
  } else {
    report["calibration"] = nullptr;
  }

  json outliers = json::array();
  for (const auto& o : s.outlier_observations) {
    outliers.push_back({{"capture", ds.captures[static_cast<std::size_t>(o.capture)].id},
                        {"marker", markerName(ds.board, o.marker)},
                        {"residual_mm", o.residual_mm},
                        {"residual_sigma", o.residual_sigma}});
  }
  json pairs = json::array();
  for (const auto& p : s.displacement.pairs) {
    pairs.push_back({{"captures", json::array({ds.captures[static_cast<std::size_t>(p.capture_a)].id,
                                               ds.captures[static_cast<std::size_t>(p.capture_b)].id})},
                     {"robot_move_mm", p.robot_move_mm},
                     {"markers", p.markers},
                     {"rms_mm", p.rms_mm},
                     {"max_mm", p.max_mm}});
  }
  json per_marker = json::array();
  for (const auto& m : s.displacement.markers) {
    per_marker.push_back({{"marker", markerName(ds.board, m.marker)}, {"pairs", m.pairs},
                          {"rms_mm", m.rms_mm}, {"max_mm", m.max_mm}});
  }
  report["rotation_fit"] = {{"residual_rms_mm", s.displacement.rms_mm},
                            {"residual_max_mm", s.displacement.max_mm},
                            {"outliers", outliers},
                            {"pairs", pairs},
                            {"markers", per_marker}};
  json contacts = json::array();
  for (const auto& c : s.contacts) {
    contacts.push_back({{"marker", markerName(ds.board, c.marker)},
                        {"captures", c.captures},
                        {"inlier", c.inlier},
                        {"residual_mm", c.residual_norm_mm},
                        {"residual_xyz_mm", vec(c.residual_mm)},
                        {"estimate_mm", vec(c.tool_t_sensor_mm)},
                        {"disagreement_mm", c.disagreement_mm},
                        {"disagreement_sigma", c.disagreement_sigma},
                        {"agrees_with", c.agrees_with},
                        {"nearest_mm", c.nearest_mm}});
  }
  report["contacts"] = contacts;
  json checks = json::array();
  for (std::size_t k = 0; k < s.checks.size(); ++k) {
    const calib::CheckResult& c = s.checks[k];
    checks.push_back({{"marker", markerName(ds.board, c.marker)},
                      {"captures", c.captures},
                      {"measured", vec(c.measured_mm)},
                      {"predicted", vec(c.predicted_mm)},
                      {"error_xyz_mm", vec(c.error_mm)},
                      {"error_mm", c.error_norm_mm},
                      {"predicted_sigma_xyz_mm", vec(c.predicted_sigma_mm)},
                      {"expected_error_mm", c.expected_error_mm}});
  }
  report["checks"] = checks;
  report["summary"] = {{"check_mean_mm", s.check_mean_mm},
                       {"check_max_mm", s.check_max_mm},
                       {"check_expected_mm", s.check_expected_mm},
                       {"checks", s.checks.size()}};
  report["diagnostics"] = {
      {"motion", {{"ok", s.motion.ok}, {"rank", s.motion.rank}, {"condition", finiteOrNull(s.motion.condition)},
                  {"rotation_sigma_deg", s.motion.rotation_sigma_deg}, {"message", s.motion.message}}},
      {"units", {{"ok", s.units.ok}, {"sensor_to_robot", s.units.sensor_to_robot},
                 {"message", s.units.message}}}};
  if (s.axes) {
    report["diagnostics"]["gantry_axes"] = {{"scale_error_ppm", vec(s.axes->scale_error_ppm)},
                                            {"scale_sigma_ppm", vec(s.axes->scale_sigma_ppm)},
                                            {"squareness_deg", vec(s.axes->squareness_deg)},
                                            {"squareness_sigma_deg", vec(s.axes->squareness_sigma_deg)},
                                            {"fit_rms_mm", s.axes->fit_rms_mm}};
  }
  return report;
}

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

/// A horizontal-axis bar chart as inline SVG: one bar per label, values in mm.
std::string barChart(const std::string& title, const std::vector<std::string>& labels, const std::vector<double>& values,
                     const std::vector<bool>& highlight, double reference = 0.0) {
  if (values.empty()) return "<p>" + htmlEscape(title) + ": none.</p>";
  const double vmax = std::max(reference, *std::max_element(values.begin(), values.end()));
  const double top = vmax > 0 ? vmax * 1.1 : 1.0;
  const int bar = 14, gap = 4, left = 90, width = 520;
  const int height = static_cast<int>(values.size()) * (bar + gap) + 30;
  std::ostringstream svg;
  svg << "<figure><figcaption>" << htmlEscape(title) << "</figcaption><svg xmlns='http://www.w3.org/2000/svg' width='"
      << left + width + 80 << "' height='" << height << "' role='img'>";
  for (std::size_t i = 0; i < values.size(); ++i) {
    const int y = static_cast<int>(i) * (bar + gap) + 4;
    const double w = std::max(0.0, values[i]) / top * width;
    svg << "<text x='" << left - 6 << "' y='" << y + bar - 3 << "' text-anchor='end' font-size='11'>"
        << htmlEscape(labels[i]) << "</text>";
    svg << "<rect x='" << left << "' y='" << y << "' width='" << fmt::format("{:.1f}", w) << "' height='" << bar
        << "' fill='" << (highlight.size() > i && highlight[i] ? "#d9534f" : "#4a7fb5") << "'/>";
    svg << "<text x='" << left + static_cast<int>(w) + 4 << "' y='" << y + bar - 3 << "' font-size='11'>"
        << fmt::format("{:.4f}", values[i]) << "</text>";
  }
  if (reference > 0) {
    const double x = left + reference / top * width;
    svg << "<line x1='" << x << "' y1='0' x2='" << x << "' y2='" << height - 20
        << "' stroke='#888' stroke-dasharray='4 3'/><text x='" << x << "' y='" << height - 6
        << "' font-size='10' text-anchor='middle'>expected " << fmt::format("{:.4f}", reference) << "</text>";
  }
  svg << "</svg></figure>";
  return svg.str();
}

}  // namespace

std::string reportHtml(const CalibrationRun& run) {
  const Dataset& ds = run.dataset;
  std::ostringstream h;
  h << "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>gantrycal report: "
    << htmlEscape(ds.file.string()) << "</title><style>"
    << "body{font-family:sans-serif;margin:2em;max-width:1100px;color:#222}"
    << ".card{border:1px solid #ccc;border-radius:6px;padding:1em;margin-bottom:1.5em}"
    << ".ok{border-left:6px solid #3c763d}.fail{border-left:6px solid #d9534f}"
    << "table{border-collapse:collapse}td,th{border:1px solid #ddd;padding:3px 8px;font-size:13px;text-align:right}"
    << "th{background:#f4f4f4}td.l,th.l{text-align:left}pre{background:#f7f7f7;padding:.8em;overflow:auto}"
    << ".warn{color:#8a6d3b}figure{margin:1em 0}figcaption{font-weight:bold;margin-bottom:4px}"
    << "</style></head><body>";
  h << "<h1>gantrycal calibration report</h1><p>Dataset: <code>" << htmlEscape(ds.file.string()) << "</code></p>";
  h << "<div class='card " << (run.ok ? "ok" : "fail") << "'><h2>" << (run.ok ? "Calibrated" : "Failed") << "</h2>";
  if (!run.ok) h << "<p><strong>error:</strong> " << htmlEscape(run.error) << "</p>";
  if (run.solve && run.solve->ok()) {
    const auto& s = *run.solve;
    const Eigen::Quaterniond q = quaternion(s.tool_R_sensor);
    h << "<p>tool_T_sensor (p_tool = R p_sensor + t, mm)";
    if (s.best_effort) h << " — <strong class='warn'>BEST EFFORT: the contacts disagree</strong>";
    h << "</p><table>";
    for (int i = 0; i < 3; ++i) {
      h << "<tr>";
      for (int j = 0; j < 3; ++j) h << "<td>" << fmt::format("{:.9f}", s.tool_R_sensor(i, j)) << "</td>";
      h << "<td><strong>" << fmt::format("{:.4f}", s.tool_t_sensor_mm(i)) << "</strong></td></tr>";
    }
    h << "</table><p>quaternion xyzw: " << fmt::format("[{:.9f}, {:.9f}, {:.9f}, {:.9f}]", q.x(), q.y(), q.z(), q.w())
      << "</p>";
    if (s.uncertainty) {
      h << "<p>uncertainty (1 sigma): rotation " << fmt::format("{:.4f}", s.uncertainty->rotation_deg)
        << " deg, translation " << fmt::format("[{:.4f}, {:.4f}, {:.4f}]", s.uncertainty->translation_mm.x(),
                                               s.uncertainty->translation_mm.y(), s.uncertainty->translation_mm.z())
        << " mm</p>";
    }
    if (!s.checks.empty()) {
      h << "<p>checks: mean " << fmt::format("{:.4f}", s.check_mean_mm) << " mm, max "
        << fmt::format("{:.4f}", s.check_max_mm) << " mm over " << s.checks.size() << " (expected "
        << fmt::format("{:.4f}", s.check_expected_mm) << " mm)</p>";
    }
  }
  if (!run.warnings.empty()) {
    h << "<h3>Warnings</h3><ul>";
    for (const auto& w : run.warnings) h << "<li class='warn'>" << htmlEscape(w) << "</li>";
    h << "</ul>";
  }
  h << "</div>";

  h << "<h2>Captures</h2>";
  for (const auto& c : run.captures) {
    const auto& spec = ds.captures[static_cast<std::size_t>(c.index)];
    int used = 0;
    for (const auto& m : c.markers) used += m.valid() ? 1 : 0;
    h << "<div class='card " << (c.ok ? "ok" : "fail") << "'><h3>" << htmlEscape(c.id) << "</h3>";
    h << "<p><code>" << htmlEscape(spec.cloud.string()) << "</code>, robot "
      << fmt::format("[{:.3f}, {:.3f}, {:.3f}]", spec.robot_mm.x(), spec.robot_mm.y(), spec.robot_mm.z()) << " mm</p>";
    if (!c.thumbnail_png.empty()) {
      h << "<img alt='capture " << htmlEscape(c.id) << " with the markers found' src='data:image/png;base64,"
        << base64(c.thumbnail_png) << "'>";
    }
    h << "<table><tr><th>size</th><th>valid</th><th>plane RMS (mm)</th><th>markers found</th><th>used</th>"
      << "<th>dropped</th><th>seconds</th></tr><tr><td>" << c.width << " x " << c.height << "</td><td>"
      << fmt::format("{:.1f}%", 100 * c.valid_ratio) << "</td><td>" << fmt::format("{:.4f}", c.plane_rms_mm)
      << "</td><td>" << c.markers_found << " / " << c.markers_expected << "</td><td>" << used << "</td><td>"
      << c.markers_found - used << "</td><td>" << fmt::format("{:.3f}", c.seconds) << "</td></tr></table>";
    if (!c.ok) h << "<p><strong>error:</strong> " << htmlEscape(c.error) << "</p>";
    for (const auto& u : c.unusable) h << "<p class='warn'>" << htmlEscape(u) << "</p>";
    h << "</div>";
  }

  if (run.solve) {
    const auto& s = *run.solve;
    std::set<int> outlier_markers(s.outlier_markers.begin(), s.outlier_markers.end());
    std::vector<std::string> labels;
    std::vector<double> values;
    std::vector<bool> flagged;
    for (const auto& m : s.displacement.markers) {
      labels.push_back(ds.board.marker(m.marker).toString());
      values.push_back(m.rms_mm);
      flagged.push_back(outlier_markers.count(m.marker) > 0);
    }
    h << "<h2>Residuals</h2>" << barChart("Displacement residual per marker, RMS (mm); red: outlier", labels, values, flagged);
    labels.clear(); values.clear(); flagged.clear();
    for (const auto& c : s.contacts) {
      labels.push_back(ds.board.marker(c.marker).toString());
      values.push_back(c.disagreement_mm);
      flagged.push_back(!c.inlier);
    }
    h << barChart("Contact disagreement with the consensus translation (mm); red: outside the consensus", labels,
                  values, flagged);
    labels.clear(); values.clear(); flagged.clear();
    for (const auto& c : s.checks) {
      labels.push_back(ds.board.marker(c.marker).toString());
      values.push_back(c.error_norm_mm);
      flagged.push_back(false);
    }
    h << barChart("Check error, predicted vs touched (mm)", labels, values, flagged, s.check_expected_mm);
  }
  h << "<h2>Pipeline configuration used</h2><pre>" << htmlEscape(run.config.toYaml()) << "</pre>";
  h << "<p>Timings (s): ";
  for (const auto& [k, v] : run.timings_s) h << htmlEscape(k) << " " << fmt::format("{:.3f}", v) << "; ";
  h << "</p></body></html>\n";
  return h.str();
}

std::vector<std::string> writeOutputs(const CalibrationRun& run, const fs::path& out_dir, bool html,
                                      const std::vector<ExportFormat>& exports) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec || !fs::is_directory(out_dir)) {
    throw std::runtime_error("cannot create the output folder " + out_dir.string() + ": " +
                             (ec ? ec.message() : std::string("a file of that name exists")) +
                             "; choose another with --out");
  }
  std::vector<std::pair<fs::path, std::string>> files;
  files.emplace_back(out_dir / "report.json", jsonText(reportJson(run)) + "\n");
  std::vector<std::string> notes;
  if (run.ok) {
    const fs::path calibration_file = out_dir / "calibration.yaml";
    const std::string calibration_text = calibrationYaml(run);
    files.emplace_back(calibration_file, calibration_text);
    if (html) files.emplace_back(out_dir / "report.html", reportHtml(run));
    if (!exports.empty()) {
      // From the file's own text, so an export says exactly what calibration.yaml says.
      CalibrationFile calibration;
      try {
        calibration = parseCalibrationYaml(calibration_text, calibration_file);
      } catch (const CalibrationFileError& e) {  // we wrote it: not the user's input
        throw std::logic_error(std::string("calibration.yaml as written does not read back: ") + e.what());
      }
      for (const ExportFormat format : exports) {
        ExportOptions options;
        options.format = format;
        ExportResult exported = exportCalibration(calibration, options);
        files.emplace_back(out_dir / exportFileName(format), std::move(exported.text));
        for (auto& note : exported.notes) notes.push_back(std::move(note));
      }
    }
  }
  writeFilesAtomically(files);
  if (run.ok) {
    // Exports of an earlier calibration.yaml would contradict the new one.
    for (const ExportFormat format : allExportFormats()) {
      if (std::find(exports.begin(), exports.end(), format) != exports.end()) continue;
      std::error_code ignored;
      fs::remove(out_dir / exportFileName(format), ignored);
    }
  }
  if (!run.ok || !html) {
    // A report.html of an earlier run would contradict this report.json; the earlier
    // calibration.yaml itself is left as it was.
    std::error_code removed;
    fs::remove(out_dir / "report.html", removed);
    if (removed) {
      throw std::runtime_error("cannot remove the earlier " + (out_dir / "report.html").string() + ": " + removed.message());
    }
  }
  return notes;
}

std::string jsonText(const nlohmann::json& j, int indent) {
  return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace gantrycal::pipeline
