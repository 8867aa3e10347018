// What the report writers share (report_common.h), and writing them: writeOutputs puts
// calibration.yaml (report_calibration_yaml.cpp), report.json (report_json.cpp) and report.html
// (report_html.cpp) into the output folder, all or nothing.
#include <gantrycal/pipeline/report.h>

#include "report_common.h"

#include <gantrycal/pipeline/file_io.h>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>

namespace gantrycal::pipeline {
namespace fs = std::filesystem;
using nlohmann::json;

namespace reporting {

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

std::string markerText(const Board& board, int index) { return board.marker(index).toString(); }

std::string fixed(double v, int decimals) { return fmt::format("{:.{}f}", v, decimals); }

json finiteOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

const calib::SolveResult& movesOf(const CalibrationRun& run) {
  static const calib::SolveResult kNoMoves = [] {
    calib::SolveResult none;
    none.motion.ok = true;
    none.units.ok = true;
    none.units.sensor_to_robot = 1.0;
    return none;
  }();
  return run.eye_in_hand ? *run.eye_in_hand : kNoMoves;
}

std::string methodOf(const CalibrationRun& run) {
  if (run.eye_in_hand) return calib::methodName(run.eye_in_hand->method);
  return run.after_c ? "sensor_after_c" : "eye_to_hand";
}

Eigen::Quaterniond quaternion(const Eigen::Matrix3d& r) {
  Eigen::Quaterniond q(r);
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1.0;
  return q;
}

std::vector<const calib::CheckResult*> seenChecks(const calib::Calibration& s) {
  std::vector<const calib::CheckResult*> out;
  for (const auto& c : s.checks) {
    if (c.captures > 0) out.push_back(&c);
  }
  return out;
}

std::set<std::pair<int, int>> outlierObservations(const std::optional<calib::SolveResult>& solve) {
  std::set<std::pair<int, int>> outliers;  // (capture, marker)
  if (solve) {
    for (const auto& o : solve->outlier_observations) outliers.insert({o.capture, o.marker});
  }
  return outliers;
}

}  // namespace reporting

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
  // A refusal has its page too: the cause on top, then what the run saw (issue 26).
  if (html) files.emplace_back(out_dir / "report.html", reportHtml(run));
  std::vector<std::string> notes;
  std::vector<ExportFormat> written;
  if (run.ok) {
    const fs::path calibration_file = out_dir / "calibration.yaml";
    const std::string calibration_text = calibrationYaml(run);
    files.emplace_back(calibration_file, calibration_text);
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
        try {
          ExportResult exported = exportCalibration(calibration, options);
          files.emplace_back(out_dir / exportFileName(format), std::move(exported.text));
          written.push_back(format);
          for (auto& note : exported.notes) notes.push_back(std::move(note));
        } catch (const ExportRefused& e) {
          // A notation that would leave out the sensor's correction is not written unasked.
          notes.push_back(exportFileName(format) + " was not written: " + e.what() + " (`gantrycal export " +
                          calibration_file.string() + " --format " + std::string(toString(format)) +
                          " --rigid-part`)");
        }
      }
    }
  }
  writeFilesAtomically(files);
  if (run.ok) {
    // Exports of an earlier calibration.yaml would contradict the new one.
    for (const ExportFormat format : allExportFormats()) {
      if (std::find(written.begin(), written.end(), format) != written.end()) continue;
      std::error_code ignored;
      fs::remove(out_dir / exportFileName(format), ignored);
    }
  }
  if (!html) {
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
