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

namespace {

/// map[key]; an optional key written with no value counts as left out.
YAML::Node given(const YAML::Node& map, const char* key) {
  const YAML::Node n = map[key];
  return n && !n.IsNull() ? n : YAML::Node(YAML::NodeType::Undefined);
}

/// expected.yaml's c_axis (regression.h): tcp_on_axis: true alone, or the axis's three values.
ExpectedCAxis readCAxis(const YamlReader& r, const YAML::Node& node) {
  r.expectKeys(node, "c_axis", {"sensor", "tcp_on_axis", "direction", "tcp_offset", "encoder_scale"});
  ExpectedCAxis a;
  if (const YAML::Node n = given(node, "sensor")) {
    a.sensor = r.string(n, "c_axis.sensor");
    if (a.sensor != "before_c" && a.sensor != "after_c") {
      r.fail(n, "c_axis.sensor", "expected before_c or after_c, got '" + a.sensor + "'");
    }
  }
  if (const YAML::Node n = given(node, "tcp_on_axis")) a.tcp_on_axis = r.boolean(n, "c_axis.tcp_on_axis");
  if (a.tcp_on_axis) {
    for (const char* key : {"direction", "tcp_offset", "encoder_scale"}) {
      if (given(node, key)) {
        r.fail(node[key], std::string("c_axis.") + key,
               "a run that found the TCP on the axis measured no axis; remove direction, tcp_offset and "
               "encoder_scale (or tcp_on_axis)");
      }
    }
    return a;
  }
  const YAML::Node direction = r.required(node, "c_axis", "direction");
  a.direction = r.vector3(direction, "c_axis.direction");
  if (std::abs(a.direction.norm() - 1.0) > 1e-3) {
    r.fail(direction, "c_axis.direction",
           fmt::format("expected a unit vector (calibration.yaml's c_axis.direction), got one of length {:.9f}",
                       a.direction.norm()));
  }
  a.direction.normalize();
  a.tcp_offset_mm = r.vector3(r.required(node, "c_axis", "tcp_offset"), "c_axis.tcp_offset", "mm");
  a.encoder_scale = r.number(r.required(node, "c_axis", "encoder_scale"), "c_axis.encoder_scale");
  if (a.direction.z() < 0.0) {  // the same turn, as the solves write it (tool_axis.h: z positive)
    a.direction = -a.direction;
    a.encoder_scale = -a.encoder_scale;
  }
  return a;
}

}  // namespace

Expectation loadExpectation(const fs::path& file) {
  const auto r = YamlReader::throwing<ExpectationError>(file, " (see gantrycal/pipeline/regression.h)");
  const YAML::Node root = r.loadFile();  // const: a look-up of a missing key must not insert it
  if (r.isEmpty(root)) r.failFile("the file is empty; expected 'format: gantrycal-expected/1'");
  r.expectKeys(root, "", {"format", "exit_code", "error_contains", "set", "rotation", "translation",
                          "check_mean_mm", "check_max_mm", "tolerance", "truth", "c_axis"});
  const YAML::Node format = r.required(root, "", "format");
  if (r.string(format, "format") != "gantrycal-expected/1") {
    r.fail(format, "format", "expected 'gantrycal-expected/1', got '" + format.Scalar() + "'");
  }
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
  if (const YAML::Node n = given(root, "c_axis")) e.c_axis = readCAxis(r, n);
  if (const YAML::Node tol = given(root, "tolerance")) {
    r.expectKeys(tol, "tolerance", {"rotation_deg", "translation_mm", "check_mm", "c_axis_deg", "tcp_offset_mm",
                                    "encoder_scale"});
    if (const YAML::Node n = given(tol, "rotation_deg")) e.tolerance_rotation_deg = r.number(n, "tolerance.rotation_deg");
    if (const YAML::Node n = given(tol, "translation_mm")) {
      e.tolerance_translation_mm = r.number(n, "tolerance.translation_mm");
    }
    if (const YAML::Node n = given(tol, "check_mm")) e.tolerance_check_mm = r.number(n, "tolerance.check_mm");
    if (const YAML::Node n = given(tol, "c_axis_deg")) e.tolerance_c_axis_deg = r.number(n, "tolerance.c_axis_deg");
    if (const YAML::Node n = given(tol, "tcp_offset_mm")) {
      e.tolerance_tcp_offset_mm = r.number(n, "tolerance.tcp_offset_mm");
    }
    if (const YAML::Node n = given(tol, "encoder_scale")) {
      e.tolerance_encoder_scale = r.number(n, "tolerance.encoder_scale");
    }
  }
  if (const YAML::Node truth = given(root, "truth")) {
    r.expectKeys(truth, "truth", {"rotation_deg", "translation_mm", "c_axis_deg", "tcp_offset_mm", "encoder_scale"});
    if (const YAML::Node n = given(truth, "rotation_deg")) e.truth_rotation_deg = r.number(n, "truth.rotation_deg");
    if (const YAML::Node n = given(truth, "translation_mm")) e.truth_translation_mm = r.number(n, "truth.translation_mm");
    if (const YAML::Node n = given(truth, "c_axis_deg")) e.truth_c_axis_deg = r.number(n, "truth.c_axis_deg");
    if (const YAML::Node n = given(truth, "tcp_offset_mm")) e.truth_tcp_offset_mm = r.number(n, "truth.tcp_offset_mm");
    if (const YAML::Node n = given(truth, "encoder_scale")) e.truth_encoder_scale = r.number(n, "truth.encoder_scale");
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
  auto vector = [&](const char* key, const Eigen::Vector3d& v) {
    out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq << v.x() << v.y() << v.z() << YAML::EndSeq;
  };
  if (e.c_axis) {
    out << YAML::Key << "c_axis" << YAML::Value << YAML::BeginMap;
    if (!e.c_axis->sensor.empty()) out << YAML::Key << "sensor" << YAML::Value << e.c_axis->sensor;
    if (e.c_axis->tcp_on_axis) {
      out << YAML::Key << "tcp_on_axis" << YAML::Value << true;
    } else {
      vector("direction", e.c_axis->direction);
      vector("tcp_offset", e.c_axis->tcp_offset_mm);
      out << YAML::Key << "encoder_scale" << YAML::Value << e.c_axis->encoder_scale;
    }
    out << YAML::EndMap;
  }
  out << YAML::Key << "tolerance" << YAML::Value << YAML::BeginMap << YAML::Key << "rotation_deg" << YAML::Value
      << e.tolerance_rotation_deg << YAML::Key << "translation_mm" << YAML::Value << e.tolerance_translation_mm
      << YAML::Key << "check_mm" << YAML::Value << e.tolerance_check_mm;
  const Expectation defaults;
  // Only with a C axis (or tolerances of one given): an expected.yaml without one keeps its bytes.
  if (e.c_axis || e.tolerance_c_axis_deg != defaults.tolerance_c_axis_deg ||
      e.tolerance_tcp_offset_mm != defaults.tolerance_tcp_offset_mm ||
      e.tolerance_encoder_scale != defaults.tolerance_encoder_scale) {
    out << YAML::Key << "c_axis_deg" << YAML::Value << e.tolerance_c_axis_deg << YAML::Key << "tcp_offset_mm"
        << YAML::Value << e.tolerance_tcp_offset_mm << YAML::Key << "encoder_scale" << YAML::Value
        << e.tolerance_encoder_scale;
  }
  out << YAML::EndMap;
  const std::pair<const char*, const std::optional<double>*> truth[] = {
      {"rotation_deg", &e.truth_rotation_deg},   {"translation_mm", &e.truth_translation_mm},
      {"c_axis_deg", &e.truth_c_axis_deg},       {"tcp_offset_mm", &e.truth_tcp_offset_mm},
      {"encoder_scale", &e.truth_encoder_scale}};
  if (std::any_of(std::begin(truth), std::end(truth), [](const auto& t) { return t.second->has_value(); })) {
    out << YAML::Key << "truth" << YAML::Value << YAML::BeginMap;
    for (const auto& [key, bound] : truth) {
      if (*bound) out << YAML::Key << key << YAML::Value << **bound;
    }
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

namespace {

using Rows = std::vector<RegressionRow>;

void addRow(Rows& rows, std::string quantity, std::string expected, std::string actual, std::string limit, bool ok) {
  rows.push_back({std::move(quantity), std::move(expected), std::move(actual), std::move(limit), ok});
}

/// The angle between two axis directions, deg. Both are as the solves write them (z positive, the
/// turn's sense in the encoder scale's sign), so a direction turned round is 180 deg off.
double axisAngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * calib::kDegPerRad;
}

/// The two TCP offsets' difference across `axis` (unit): the offset is perpendicular to its own
/// axis, so along it the difference is only the tilt's error times the radius, which the
/// direction's row holds; across it is what tcp_offset_sigma_mm states.
double offsetAcrossDistance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& axis) {
  const Eigen::Vector3d d = a - b;
  return (d - d.dot(axis) * axis).norm();
}

/// Which side of C the run's sensor is: after_c when that solve ran, else before_c.
std::string sensorSide(const CalibrationRun& run) { return run.after_c ? "after_c" : "before_c"; }

/// A distance within its bound: "0", the distance, "<= bound".
void addDistance(Rows& rows, std::string quantity, double d, double bound) {
  addRow(rows, std::move(quantity), "0", fmt::format("{:.5f}", d), fmt::format("<= {}", bound), d <= bound);
}

/// An encoder scale against another: the two values and "+- bound".
void addScale(Rows& rows, std::string quantity, double expected, double actual, double bound) {
  addRow(rows, std::move(quantity), fmt::format("{:.7f}", expected), fmt::format("{:.7f}", actual),
         fmt::format("+- {}", bound), std::abs(actual - expected) <= bound);
}

/// What a run's C axis is, for the "C axis" row: measured, the TCP on the axis, or why not.
std::string cAxisState(const CalibrationRun& run) {
  if (const calib::ToolAxisResult* a = run.measuredCAxis()) {
    return a->status == calib::ToolAxisStatus::tool_on_axis ? "TCP on the axis" : "measured";
  }
  if (run.c_axis) return std::string("not measured (") + calib::toolAxisStatusName(run.c_axis->status) + ")";
  if (run.dataset.c_axis) return "not measured (no touch away from C = 0)";
  return "none";
}

/// expected.yaml's state of the axis, as cAxisState says a run's.
std::string storedState(const ExpectedCAxis& a) { return a.tcp_on_axis ? "TCP on the axis" : "measured"; }

void compareWithExpected(const Expectation& e, const calib::Calibration& s, Rows& rows) {
  if (e.rotation) {
    addDistance(rows, "rotation vs expected (deg)", rotationAngleDeg(*e.rotation, s.rotation), e.tolerance_rotation_deg);
  }
  if (e.translation_mm) {
    addDistance(rows, "translation vs expected (mm)", (*e.translation_mm - s.translation_mm).norm(),
                e.tolerance_translation_mm);
  }
  if (e.check_mean_mm) {
    addRow(rows, "check mean (mm)", fmt::format("{:.5f}", *e.check_mean_mm), fmt::format("{:.5f}", s.check_mean_mm),
           fmt::format("<= {:.5f}", *e.check_mean_mm + e.tolerance_check_mm),
           s.check_mean_mm <= *e.check_mean_mm + e.tolerance_check_mm);
  }
  if (e.check_max_mm) {
    addRow(rows, "check max (mm)", fmt::format("{:.5f}", *e.check_max_mm), fmt::format("{:.5f}", s.check_max_mm),
           fmt::format("<= {:.5f}", *e.check_max_mm + e.tolerance_check_mm),
           s.check_max_mm <= *e.check_max_mm + e.tolerance_check_mm);
  }
}

/// The C axis against the stored one: the state (measured, TCP on the axis), then each value.
/// An axis the run measured that expected.yaml does not hold (written before 0.2.10, or a C axis
/// added to the dataset) is listed, not failed: --update stores it.
void compareCAxis(const Expectation& e, const CalibrationRun& run, Rows& rows) {
  const calib::ToolAxisResult* a = run.measuredCAxis();
  if (!e.c_axis) {
    if (a) addRow(rows, "C axis", "(not stored)", cAxisState(run), "--update stores it", true);
    return;
  }
  const std::string stored = storedState(*e.c_axis);
  const std::string state = cAxisState(run);
  addRow(rows, "C axis", stored, state, "equal", state == stored);
  if (!e.c_axis->sensor.empty() && a) {
    const std::string side = sensorSide(run);
    addRow(rows, "C axis sensor", e.c_axis->sensor, side, "equal", side == e.c_axis->sensor);
  }
  if (state != stored || e.c_axis->tcp_on_axis) return;
  addDistance(rows, "C axis vs expected (deg)", axisAngleDeg(e.c_axis->direction, a->direction_base),
              e.tolerance_c_axis_deg);
  addDistance(rows, "TCP offset vs expected (mm)",
              offsetAcrossDistance(e.c_axis->tcp_offset_mm, a->offset_mm, a->direction_base), e.tolerance_tcp_offset_mm);
  addScale(rows, "encoder scale vs expected", e.c_axis->encoder_scale, a->encoder_scale, e.tolerance_encoder_scale);
}

/// The transform and the C axis against truth.yaml, where expected.yaml bounds them.
void compareWithTruth(const Expectation& e, const CalibrationRun& run, const fs::path& file, Rows& rows) {
  const bool axis_bounded = e.truth_c_axis_deg || e.truth_tcp_offset_mm || e.truth_encoder_scale;
  if (!(e.truth_rotation_deg || e.truth_translation_mm || axis_bounded) || !fs::exists(file)) return;
  Truth truth;
  try {
    truth = loadTruth(file);
  } catch (const std::exception& ex) {
    addRow(rows, "truth.yaml", "readable", ex.what(), "readable", false);
    return;
  }
  const calib::Calibration& s = *run.calibration();
  if (e.truth_rotation_deg) {
    addDistance(rows, "rotation vs truth (deg)", rotationAngleDeg(truth.tool_R_sensor, s.rotation), *e.truth_rotation_deg);
  }
  if (e.truth_translation_mm) {
    addDistance(rows, "translation vs truth (mm)", (truth.tool_t_sensor_mm - s.translation_mm).norm(),
                *e.truth_translation_mm);
  }
  if (!axis_bounded) return;
  const calib::ToolAxisResult* a = run.measuredCAxis();
  if (!truth.c_axis || !a || a->status != calib::ToolAxisStatus::ok) {
    // Bounds on an axis that one side does not have: the dataset or its expectation is wrong.
    addRow(rows, "C axis vs truth", "an axis in both", fmt::format("truth.yaml: {}, run: {}",
                                                                   truth.c_axis ? "an axis" : "none", cAxisState(run)),
           "both", false);
    return;
  }
  if (e.truth_c_axis_deg) {
    addDistance(rows, "C axis vs truth (deg)", axisAngleDeg(truth.c_axis->direction, a->direction_base),
                *e.truth_c_axis_deg);
  }
  if (e.truth_tcp_offset_mm) {
    addDistance(rows, "TCP offset vs truth (mm)",
                offsetAcrossDistance(truth.c_axis->tcp_offset_mm, a->offset_mm, a->direction_base),
                *e.truth_tcp_offset_mm);
  }
  if (e.truth_encoder_scale) {
    addScale(rows, "encoder scale vs truth", truth.c_axis->encoder_scale, a->encoder_scale, *e.truth_encoder_scale);
  }
}

/// expected.yaml as this run would write it: its exit code and results, the rest kept.
Expectation updatedExpectation(const Expectation& expected, const CalibrationRun& run) {
  Expectation fresh = expected;
  fresh.exit_code = run.exit_code;
  fresh.rotation.reset();
  fresh.translation_mm.reset();
  fresh.check_mean_mm.reset();
  fresh.check_max_mm.reset();
  fresh.c_axis.reset();
  if (!run.ok) return fresh;
  const calib::Calibration& c = *run.calibration();
  fresh.rotation = c.rotation;
  fresh.translation_mm = c.translation_mm;
  if (!c.checks.empty()) {
    fresh.check_mean_mm = c.check_mean_mm;
    fresh.check_max_mm = c.check_max_mm;
  }
  if (const calib::ToolAxisResult* a = run.measuredCAxis()) {
    ExpectedCAxis stored;
    stored.sensor = sensorSide(run);
    stored.tcp_on_axis = a->status == calib::ToolAxisStatus::tool_on_axis;
    if (!stored.tcp_on_axis) {
      stored.direction = a->direction_base;
      stored.tcp_offset_mm = a->offset_mm;
      stored.encoder_scale = a->encoder_scale;
    }
    fresh.c_axis = stored;
  }
  return fresh;
}

}  // namespace

RegressionResult runRegression(const fs::path& dir, bool update, int threads) {
  const auto t0 = std::chrono::steady_clock::now();
  RegressionResult result;
  result.dataset = dir;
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
    expected = updatedExpectation(expected, run);
    saveExpectation(expected, dir / "expected.yaml");
    result.updated = true;
  }

  Rows& rows = result.rows;
  addRow(rows, "exit code", std::to_string(expected.exit_code), std::to_string(run.exit_code), "equal",
         run.exit_code == expected.exit_code);
  if (!expected.error_contains.empty()) {
    addRow(rows, "error names", expected.error_contains, run.error.empty() ? "(none)" : run.error, "contains",
           run.error.find(expected.error_contains) != std::string::npos);
  }
  if (run.ok && run.calibration()) {
    compareWithExpected(expected, *run.calibration(), rows);
    compareCAxis(expected, run, rows);
    compareWithTruth(expected, run, dir / "truth.yaml", rows);
  }
  result.ok = std::all_of(rows.begin(), rows.end(), [](const RegressionRow& r) { return r.ok; });
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace gantrycal::pipeline
