// Regression checks against expected.yaml and truth.yaml.
#include <gantrycal/pipeline/regression.h>

#include <gantrycal/calib/angles.h>
#include <gantrycal/pipeline/file_io.h>
#include <gantrycal/pipeline/truth.h>

#include "yaml_reader.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <numeric>

namespace gantrycal::pipeline {
namespace fs = std::filesystem;

double rotationAngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * calib::kDegPerRad;
}

Expectation loadExpectation(const fs::path& file) {
  const auto r = YamlReader::throwing<ExpectationError>(file, " (see gantrycal/pipeline/regression.h)");
  const YAML::Node root = r.loadFile();  // const: a look-up of a missing key must not insert it
  if (r.isEmpty(root)) r.failFile("the file is empty; expected 'format: gantrycal-expected/1'");
  r.expectKeys(root, "", {"format", "exit_code", "error_contains", "set", "rotation", "translation",
                          "check_mean_mm", "check_max_mm", "tolerance", "truth"});
  const YAML::Node format = r.required(root, "", "format");
  if (r.string(format, "format") != "gantrycal-expected/1") {
    r.fail(format, "format", "expected 'gantrycal-expected/1', got '" + format.Scalar() + "'");
  }
  // An optional key written with no value counts as left out.
  auto given = [](const YAML::Node& map, const char* key) {
    const YAML::Node n = map[key];
    return n && !n.IsNull() ? n : YAML::Node(YAML::NodeType::Undefined);
  };
  Expectation e;
  if (const YAML::Node n = given(root, "exit_code")) e.exit_code = r.integer(n, "exit_code");
  if (const YAML::Node n = given(root, "error_contains")) e.error_contains = r.string(n, "error_contains");
  if (const YAML::Node n = given(root, "set")) {
    r.expectSequence(n, "set", "stage.param=value settings");
    for (std::size_t i = 0; i < n.size(); ++i) e.set.push_back(r.string(n[i], "set[" + std::to_string(i) + "]"));
  }
  if (const YAML::Node n = given(root, "rotation")) e.rotation = r.matrix3(n, "rotation");
  if (const YAML::Node n = given(root, "translation")) e.translation_mm = r.vector3(n, "translation", "mm");
  if (const YAML::Node n = given(root, "check_mean_mm")) e.check_mean_mm = r.number(n, "check_mean_mm");
  if (const YAML::Node n = given(root, "check_max_mm")) e.check_max_mm = r.number(n, "check_max_mm");
  if (const YAML::Node tol = given(root, "tolerance")) {
    r.expectKeys(tol, "tolerance", {"rotation_deg", "translation_mm", "check_mm"});
    if (const YAML::Node n = given(tol, "rotation_deg")) e.tolerance_rotation_deg = r.number(n, "tolerance.rotation_deg");
    if (const YAML::Node n = given(tol, "translation_mm")) {
      e.tolerance_translation_mm = r.number(n, "tolerance.translation_mm");
    }
    if (const YAML::Node n = given(tol, "check_mm")) e.tolerance_check_mm = r.number(n, "tolerance.check_mm");
  }
  if (const YAML::Node truth = given(root, "truth")) {
    r.expectKeys(truth, "truth", {"rotation_deg", "translation_mm"});
    if (const YAML::Node n = given(truth, "rotation_deg")) e.truth_rotation_deg = r.number(n, "truth.rotation_deg");
    if (const YAML::Node n = given(truth, "translation_mm")) e.truth_translation_mm = r.number(n, "truth.translation_mm");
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

std::optional<Shard> parseShard(const std::string& text, std::string* error) {
  auto refuse = [&](const std::string& why) -> std::optional<Shard> {
    if (error) *error = "'" + text + "' " + why + "; write K/N for shard K of N, K from 1 to N (e.g. 1/4 ... 4/4)";
    return std::nullopt;
  };
  const std::size_t slash = text.find('/');
  if (slash == std::string::npos) return refuse("is not K/N");
  auto number = [](const char* first, const char* last, int& out) {
    const auto r = std::from_chars(first, last, out);
    return first != last && r.ec == std::errc() && r.ptr == last;
  };
  Shard s;
  if (!number(text.data(), text.data() + slash, s.index) ||
      !number(text.data() + slash + 1, text.data() + text.size(), s.count)) {
    return refuse("is not two whole numbers K/N");
  }
  constexpr int kMaxShards = 100000;
  if (s.count < 1 || s.count > kMaxShards) return refuse("has N outside 1.." + std::to_string(kMaxShards));
  if (s.index < 1 || s.index > s.count) {
    return refuse("has K = " + std::to_string(s.index) + " outside 1.." + std::to_string(s.count) +
                  " (shards are numbered from 1)");
  }
  return s;
}

std::string checkShardText(const std::string& text) {
  std::string error;
  return parseShard(text, &error) ? std::string() : error;
}

std::vector<std::size_t> shardSelection(const std::vector<std::string>& keys, const Shard& shard) {
  std::vector<std::size_t> order(keys.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return keys[a] < keys[b]; });
  std::vector<std::size_t> mine;
  const auto n = static_cast<std::size_t>(shard.count);
  const auto k = static_cast<std::size_t>(shard.index - 1);
  for (std::size_t i = k; i < order.size(); i += n) mine.push_back(order[i]);
  std::sort(mine.begin(), mine.end());  // back in the order given
  return mine;
}

std::string shardKey(const fs::path& dataset) {
  fs::path p = dataset.lexically_normal();
  if (p.filename() == "dataset.yaml") p = p.parent_path();
  std::string s = p.generic_string();
  while (s.size() > 1 && s.back() == '/') s.pop_back();
  return s.empty() ? "." : s;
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
  } catch (const std::logic_error& e) {
    // The readers throw runtime errors for bad files; a logic error is gantrycal's own bug.
    run.ok = false;
    run.exit_code = kExitInternal;
    run.refusal = "internal_error";
    run.error = std::string("internal error (a bug in gantrycal, please report it): ") + e.what();
  } catch (const std::exception& e) {
    run.ok = false;
    run.exit_code = kExitBadInput;
    run.refusal = "dataset_invalid";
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
      const calib::Calibration& c = *run.calibration();
      fresh.rotation = c.rotation;
      fresh.translation_mm = c.translation_mm;
      if (!c.checks.empty()) {
        fresh.check_mean_mm = c.check_mean_mm;
        fresh.check_max_mm = c.check_max_mm;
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
  if (run.ok && run.calibration()) {
    const calib::Calibration& s = *run.calibration();
    if (expected.rotation) {
      const double d = rotationAngleDeg(*expected.rotation, s.rotation);
      row("rotation vs expected (deg)", "0", fmt::format("{:.5f}", d), fmt::format("<= {}", expected.tolerance_rotation_deg),
          d <= expected.tolerance_rotation_deg);
    }
    if (expected.translation_mm) {
      const double d = (*expected.translation_mm - s.translation_mm).norm();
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
          const double d = rotationAngleDeg(truth.tool_R_sensor, s.rotation);
          row("rotation vs truth (deg)", "0", fmt::format("{:.5f}", d), fmt::format("<= {}", *expected.truth_rotation_deg),
              d <= *expected.truth_rotation_deg);
        }
        if (expected.truth_translation_mm) {
          const double d = (truth.tool_t_sensor_mm - s.translation_mm).norm();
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
