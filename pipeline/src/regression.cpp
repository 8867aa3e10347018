// Regression checks against expected.yaml and truth.yaml.
#include <gantrycal/pipeline/regression.h>

#include <gantrycal/pipeline/file_io.h>
#include <gantrycal/pipeline/truth.h>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>

namespace gantrycal::pipeline {
namespace fs = std::filesystem;

double rotationAngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * 180.0 / M_PI;
}

namespace {

[[noreturn]] void bad(const fs::path& file, const YAML::Node& at, const std::string& what) {
  throw std::runtime_error(file.string() + (at.IsDefined() ? ":" + std::to_string(at.Mark().line + 1) : "") + ": " + what);
}

double number(const fs::path& file, const YAML::Node& n, const std::string& key) {
  double v = 0;
  if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v)) bad(file, n, "'" + key + "': expected a number");
  return v;
}

Eigen::Vector3d vector3(const fs::path& file, const YAML::Node& n, const std::string& key) {
  if (!n.IsSequence() || n.size() != 3) bad(file, n, "'" + key + "': expected [x, y, z]");
  return {number(file, n[0], key), number(file, n[1], key), number(file, n[2], key)};
}

}  // namespace

Expectation loadExpectation(const fs::path& file) {
  YAML::Node loaded;
  try {
    loaded = YAML::Load(readFile(file));
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(file.string() + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
  const YAML::Node root = loaded;
  if (!root.IsMap() || !root["format"] || root["format"].Scalar() != "gantrycal-expected/1") {
    bad(file, root, "expected 'format: gantrycal-expected/1'");
  }
  Expectation e;
  for (const auto& kv : root) {
    const std::string key = kv.first.Scalar();
    const YAML::Node v = kv.second;
    if (key == "format") continue;
    if (key == "exit_code") {
      e.exit_code = static_cast<int>(number(file, v, key));
    } else if (key == "error_contains") {
      e.error_contains = v.Scalar();
    } else if (key == "set") {
      if (!v.IsSequence()) bad(file, v, "'set': expected a list of stage.param=value");
      for (const auto& s : v) e.set.push_back(s.Scalar());
    } else if (key == "rotation") {
      if (!v.IsSequence() || v.size() != 3) bad(file, v, "'rotation': expected 3 rows");
      Eigen::Matrix3d r;
      for (int i = 0; i < 3; ++i) r.row(i) = vector3(file, v[i], "rotation").transpose();
      e.rotation = r;
    } else if (key == "translation") {
      e.translation_mm = vector3(file, v, key);
    } else if (key == "check_mean_mm") {
      e.check_mean_mm = number(file, v, key);
    } else if (key == "check_max_mm") {
      e.check_max_mm = number(file, v, key);
    } else if (key == "tolerance" || key == "truth") {
      if (!v.IsMap()) bad(file, v, "'" + key + "': expected a mapping");
      for (const auto& t : v) {
        const std::string name = t.first.Scalar();
        const double value = number(file, t.second, key + "." + name);
        if (key == "tolerance" && name == "rotation_deg") e.tolerance_rotation_deg = value;
        else if (key == "tolerance" && name == "translation_mm") e.tolerance_translation_mm = value;
        else if (key == "tolerance" && name == "check_mm") e.tolerance_check_mm = value;
        else if (key == "truth" && name == "rotation_deg") e.truth_rotation_deg = value;
        else if (key == "truth" && name == "translation_mm") e.truth_translation_mm = value;
        else bad(file, t.first, "unknown key '" + key + "." + name + "'");
      }
    } else {
      bad(file, kv.first, "unknown key '" + key + "'");
    }
  }
  return e;
}

void saveExpectation(const Expectation& e, const fs::path& file) {
  YAML::Emitter out;
  out.SetDoublePrecision(12);
  out << YAML::BeginMap << YAML::Key << "format" << YAML::Value << "gantrycal-expected/1";
  out << YAML::Key << "exit_code" << YAML::Value << e.exit_code;
  if (!e.error_contains.empty()) out << YAML::Key << "error_contains" << YAML::Value << e.error_contains;
  if (!e.set.empty()) out << YAML::Key << "set" << YAML::Value << YAML::Flow << e.set;
  if (e.rotation) {
    out << YAML::Key << "rotation" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (int i = 0; i < 3; ++i) {
      out << YAML::Flow << YAML::BeginSeq << (*e.rotation)(i, 0) << (*e.rotation)(i, 1) << (*e.rotation)(i, 2)
          << YAML::EndSeq;
    }
    out << YAML::EndSeq;
  }
  if (e.translation_mm) {
    out << YAML::Key << "translation" << YAML::Value << YAML::Flow << YAML::BeginSeq << e.translation_mm->x()
        << e.translation_mm->y() << e.translation_mm->z() << YAML::EndSeq;
  }
  if (e.check_mean_mm) out << YAML::Key << "check_mean_mm" << YAML::Value << *e.check_mean_mm;
  if (e.check_max_mm) out << YAML::Key << "check_max_mm" << YAML::Value << *e.check_max_mm;
  out << YAML::Key << "tolerance" << YAML::Value << YAML::BeginMap << YAML::Key << "rotation_deg" << YAML::Value
      << e.tolerance_rotation_deg << YAML::Key << "translation_mm" << YAML::Value << e.tolerance_translation_mm
      << YAML::Key << "check_mm" << YAML::Value << e.tolerance_check_mm << YAML::EndMap;
  if (e.truth_rotation_deg || e.truth_translation_mm) {
    out << YAML::Key << "truth" << YAML::Value << YAML::BeginMap;
    if (e.truth_rotation_deg) out << YAML::Key << "rotation_deg" << YAML::Value << *e.truth_rotation_deg;
    if (e.truth_translation_mm) out << YAML::Key << "translation_mm" << YAML::Value << *e.truth_translation_mm;
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  writeFileAtomically(file, std::string(out.c_str()) + "\n");
}

std::vector<fs::path> findRegressionDatasets(const fs::path& root) {
  std::vector<fs::path> out;
  std::error_code ec;
  auto consider = [&](const fs::path& dir) {
    if (fs::exists(dir / "dataset.yaml", ec) && fs::exists(dir / "expected.yaml", ec)) out.push_back(dir);
  };
  consider(root);
  for (fs::recursive_directory_iterator it(root, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->is_directory(ec)) consider(it->path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

RegressionResult runRegression(const fs::path& dir, bool update, int threads) {
  const auto t0 = std::chrono::steady_clock::now();
  RegressionResult result;
  result.dataset = dir;
  auto row = [&](std::string quantity, std::string expected, std::string actual, std::string limit, bool ok) {
    result.rows.push_back({std::move(quantity), std::move(expected), std::move(actual), std::move(limit), ok});
  };
  Expectation expected;
  CalibrationRun run;
  try {
    expected = loadExpectation(dir / "expected.yaml");
    const Dataset ds = loadDataset(dir);
    PipelineConfig config;
    for (const auto& s : expected.set) config.set(s);
    RunOptions options;
    options.threads = threads;
    options.thumbnails = false;
    run = runCalibration(ds, config, options);
  } catch (const std::exception& e) {
    run.ok = false;
    run.exit_code = kExitBadInput;
    run.error = e.what();
  }
  result.error = run.error;

  if (update) {
    Expectation fresh = expected;
    fresh.exit_code = run.exit_code;
    fresh.rotation.reset();
    fresh.translation_mm.reset();
    fresh.check_mean_mm.reset();
    fresh.check_max_mm.reset();
    if (run.ok) {
      fresh.rotation = run.solve->tool_R_sensor;
      fresh.translation_mm = run.solve->tool_t_sensor_mm;
      if (!run.solve->checks.empty()) {
        fresh.check_mean_mm = run.solve->check_mean_mm;
        fresh.check_max_mm = run.solve->check_max_mm;
      }
    }
    saveExpectation(fresh, dir / "expected.yaml");
    expected = fresh;
    result.updated = true;
  }

  row("exit code", std::to_string(expected.exit_code), std::to_string(run.exit_code), "equal",
      run.exit_code == expected.exit_code);
  if (!expected.error_contains.empty()) {
    row("error names", expected.error_contains, run.error.empty() ? "(none)" : run.error, "contains",
        run.error.find(expected.error_contains) != std::string::npos);
  }
  if (run.ok && run.solve) {
    const auto& s = *run.solve;
    if (expected.rotation) {
      const double d = rotationAngleDeg(*expected.rotation, s.tool_R_sensor);
      row("rotation vs expected (deg)", "0", fmt::format("{:.5f}", d), fmt::format("<= {}", expected.tolerance_rotation_deg),
          d <= expected.tolerance_rotation_deg);
    }
    if (expected.translation_mm) {
      const double d = (*expected.translation_mm - s.tool_t_sensor_mm).norm();
      row("translation vs expected (mm)", "0", fmt::format("{:.5f}", d),
          fmt::format("<= {}", expected.tolerance_translation_mm), d <= expected.tolerance_translation_mm);
    }
    if (expected.check_mean_mm) {
      row("check mean (mm)", fmt::format("{:.5f}", *expected.check_mean_mm), fmt::format("{:.5f}", s.check_mean_mm),
          fmt::format("<= {:.5f}", *expected.check_mean_mm + expected.tolerance_check_mm),
          s.check_mean_mm <= *expected.check_mean_mm + expected.tolerance_check_mm);
    }
    if (expected.check_max_mm) {
      row("check max (mm)", fmt::format("{:.5f}", *expected.check_max_mm), fmt::format("{:.5f}", s.check_max_mm),
          fmt::format("<= {:.5f}", *expected.check_max_mm + expected.tolerance_check_mm),
          s.check_max_mm <= *expected.check_max_mm + expected.tolerance_check_mm);
    }
    if ((expected.truth_rotation_deg || expected.truth_translation_mm) && fs::exists(dir / "truth.yaml")) {
      try {
        const Truth truth = loadTruth(dir / "truth.yaml");
        if (expected.truth_rotation_deg) {
          const double d = rotationAngleDeg(truth.tool_R_sensor, s.tool_R_sensor);
          row("rotation vs truth (deg)", "0", fmt::format("{:.5f}", d), fmt::format("<= {}", *expected.truth_rotation_deg),
              d <= *expected.truth_rotation_deg);
        }
        if (expected.truth_translation_mm) {
          const double d = (truth.tool_t_sensor_mm - s.tool_t_sensor_mm).norm();
          row("translation vs truth (mm)", "0", fmt::format("{:.5f}", d),
              fmt::format("<= {}", *expected.truth_translation_mm), d <= *expected.truth_translation_mm);
        }
      } catch (const std::exception& e) {
        row("truth.yaml", "readable", e.what(), "readable", false);
      }
    }
  }
  result.ok = std::all_of(result.rows.begin(), result.rows.end(), [](const RegressionRow& r) { return r.ok; });
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace gantrycal::pipeline
