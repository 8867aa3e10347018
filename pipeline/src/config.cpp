// Pipeline configuration: one option table (option_table.h) per stage's options struct, the
// stage registry built from them, and the pipeline file (gantrycal-pipeline/1).
#include <gantrycal/pipeline/config.h>

#include <gantrycal/pipeline/file_io.h>

#include "yaml_reader.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <climits>
#include <cmath>
#include <sstream>
#include <utility>

namespace gantrycal::pipeline {

const ParamSpec* StageSpec::param(const std::string& param_name) const {
  for (const auto& p : params) {
    if (p.name == param_name) return &p;
  }
  return nullptr;
}

namespace {

/// The canonical text of a number: what reports echo and what a value is kept at.
std::string num(double v) { return fmt::format("{:g}", v); }

/// How the stages' parameters are spelled (in --set, pipeline files and reports): flags as true or
/// false, whole numbers and numbers that must not be negative (numbers kept as they are echoed),
/// choices by name. A refusal is why the value does not fit; PipelineConfig::set says where.
struct StageSyntax {
  static Refusal read(const std::string&, const std::string& v, bool& out) {
    if (v == "true" || v == "yes" || v == "on" || v == "1") { out = true; return std::nullopt; }
    if (v == "false" || v == "no" || v == "off" || v == "0") { out = false; return std::nullopt; }
    return "expected true or false";
  }
  static Refusal read(const std::string&, const std::string& value, int& out) {
    std::size_t used = 0;
    long long v = 0;
    try { v = std::stoll(value, &used); } catch (const std::exception&) { used = 0; }
    if (used == 0 || used != value.size()) return "expected a whole number";
    if (v < 0) return "must not be negative";
    if (v > INT_MAX) return "must be at most " + std::to_string(INT_MAX);
    out = static_cast<int>(v);
    return std::nullopt;
  }
  static Refusal read(const std::string& name, const std::string& value, double& out) {
    std::size_t used = 0;
    double v = 0;
    try { v = std::stod(value, &used); } catch (const std::exception&) { used = 0; }
    if (used == 0 || used != value.size() || !std::isfinite(v)) return "expected a number";
    if (v < 0) return "must not be negative";
    // Beyond these a value is a typo (an exponent, a missing decimal point), not a setting: refused
    // rather than run into moves "at least 1e300 mm" long.
    auto ends = [&](std::string_view tail) {
      return name.size() >= tail.size() && name.compare(name.size() - tail.size(), tail.size(), tail) == 0;
    };
    if (ends("sigma_mm") && v > 100.0) return "that is beyond any sensor's or robot's noise (100 mm); check the value";
    if (ends("_mm") && v > 1e6) return "that is beyond any gantry cell (1e6 mm, 1 km); check the value";
    if (ends("_px") && v > 1e5) return "that is beyond any image (100000 px); check the value";
    if (v > 1e12) return "that is beyond any value this parameter can take (1e12); check the value";
    out = std::stod(num(v));  // kept as it is echoed, so a report's configuration reruns the same
    return std::nullopt;
  }

  static std::string show(bool v) { return v ? "true" : "false"; }
  static std::string show(int v) { return std::to_string(v); }
  static std::string show(double v) { return num(v); }

  /// "true|false", "whole number", "number" or the choices joined by '|'.
  template <typename T>
  static std::string typeName(OptionKind kind, const std::vector<std::string>& choices) {
    switch (kind) {
      case OptionKind::boolean: return "true|false";
      case OptionKind::integer: return "whole number";
      case OptionKind::number: return "number";
      case OptionKind::choice: return joinNames(choices, "|", "|");
      default: break;
    }
    throw std::logic_error("gantrycal: a stage parameter is a flag, a whole number, a number or a choice");
  }
  static std::string refuseChoice(const std::string&, const std::string&, const std::vector<std::string>& names) {
    return "expected one of " + joinNames(names, ", ", ", ");
  }
};

/// The option table of one stage's options struct.
template <typename Options>
using StageTable = OptionTable<Options, StageSyntax>;

StageTable<LoadOptions> loadFields() {
  using filters::CloudUnits;
  EnumNames<std::optional<CloudUnits>> units{{std::nullopt, "dataset"}};
  for (const CloudUnits u : {CloudUnits::mm, CloudUnits::m, CloudUnits::automatic}) units.add(u, filters::toString(u));
  StageTable<LoadOptions> t;
  t.choice("cloud_units", member(&LoadOptions::cloud_units), units,
           "unit of x y z in the PCD files; 'dataset' takes sensor.cloud_units of dataset.yaml");
  t.flag("verify_frame", member(&LoadOptions::verify_frame),
         "refuse a PCD or PLY cloud that is not in its sensor's camera frame (mirrored, behind the sensor, moved "
         "into another frame), checked from its grid");
  t.flag("verify_image", member(&LoadOptions::verify_image),
         "refuse a capture's image that is shifted or mirrored against the cloud's own intensity or colour (when the "
         "cloud has one)");
  return t;
}

StageTable<filters::PlaneSegmentationOptions> segmentFields() {
  using O = filters::PlaneSegmentationOptions;
  StageTable<O> t;
  t.number("distance_threshold_mm", member(&O::distance_threshold_mm),
           "sample-consensus inlier distance to a planar segment, mm");
  t.integer("max_iterations", member(&O::max_iterations), "sample-consensus iterations per plane");
  t.number("max_depth_jump_mm", member(&O::max_depth_jump_mm),
           "points differing from a grid neighbour by more than this are flying pixels, mm");
  t.integer("max_planes", member(&O::max_planes), "planar segments searched for");
  t.number("min_board_size_mm", member(&O::min_board_size_mm),
           "smallest board extent accepted, mm; 0: 0.8 x the smaller extent of the dataset's marker grid "
           "(keeps box tops of clutter from being taken for the board)");
  return t;
}

StageTable<filters::MarkerExtractionOptions> extractFields() {
  using O = filters::MarkerExtractionOptions;
  using calib::Polarity;
  StageTable<O> t;
  t.choice("polarity", member(&O::polarity),
           EnumNames<Polarity>::of({Polarity::automatic, Polarity::dark_on_light, Polarity::light_on_dark},
                                   [](Polarity p) { return calib::toString(p); }),
           "print polarity; auto tries both");
  t.integer("region_margin_px", member(&O::region_margin_px), "margin around the board region searched, px");
  t.number("coarse_max_pixels", member(&O::coarse_max_pixels),
           "above this many pixels the detector runs on a downscaled copy first");
  t.integer("min_charuco_corners", member(&O::min_charuco_corners), "ChArUco: fewest corners accepted");
  return t;
}

StageTable<filters::BoardPlaneEstimationOptions> planeFields() {
  using O = filters::BoardPlaneEstimationOptions;
  StageTable<O> t;
  t.number("area_margin", member(&O::area_margin),
           "the board's area reaches this many marker spacings beyond the outer markers found");
  t.number("noise_sigmas", member(&O::noise_sigmas),
           "inlier band in units of the board's measured depth noise; markers whose surroundings lie farther "
           "off the plane are left out");
  t.number("min_threshold_mm", member(&O::min_threshold_mm), "the inlier band is never narrower than this, mm");
  t.integer("min_points", member(&O::min_points), "fewest points with depth on the board's area");
  return t;
}

StageTable<filters::MarkerInterpolationOptions> interpolateFields() {
  using O = filters::MarkerInterpolationOptions;
  using filters::InterpolationMethod;
  StageTable<O> t;
  t.choice("method", member(&O::method),
           EnumNames<InterpolationMethod>::of({InterpolationMethod::ray_plane, InterpolationMethod::area_ratio},
                                              [](InterpolationMethod m) { return filters::toString(m); }),
           "ray_plane: the viewing ray meets the board plane; area_ratio: the published bilinear "
           "interpolation of the four neighbours");
  t.number("ray_radius_px", member(&O::ray_radius_px), "ray_plane: radius of the disc of points the ray is fitted to, px");
  t.number("max_ray_radius_px", member(&O::max_ray_radius_px),
           "ray_plane: largest radius the disc grows to over holes, px");
  t.integer("min_ray_points", member(&O::min_ray_points), "ray_plane: fewest valid points to model a ray");
  return t;
}

StageTable<calib::SolveOptions> solveFields() {
  using O = calib::SolveOptions;
  using calib::Method;
  using calib::RobustLoss;
  using calib::SensorScaleMode;
  StageTable<O> t;
  t.choice("method", member(&O::method), EnumNames<Method>::of({Method::procrustes, Method::paper}, calib::methodName),
           "procrustes: every capture pair (ours); paper: the published two-move construction");
  t.choice("loss", member(&O::loss),
           EnumNames<RobustLoss>::of({RobustLoss::huber, RobustLoss::tukey, RobustLoss::none}, calib::robustLossName),
           "robust loss against outlier markers");
  t.flag("refine", member(&O::refine), "joint nonlinear refinement (Ceres) after the closed forms");
  t.flag("accept_best_effort", member(&O::accept_best_effort),
         "when contacts disagree, return a best-effort translation (marked as such) instead of failing");
  t.flag("accept_check_failures", member(&O::accept_check_failures),
         "when the checks disagree with the result beyond their expected error, return it with a warning "
         "instead of failing (exit 1)");
  t.flag("compensate_axes", member(&O::compensate_axes),
         "with >= 3 non-coplanar moves, correct the gantry's axis scale and squareness errors");
  t.choice("sensor_scale", [](auto& o) -> auto& { return o.sensor_scale.mode; },
           EnumNames<SensorScaleMode>::of(
               {SensorScaleMode::automatic, SensorScaleMode::uniform, SensorScaleMode::fixed},
               calib::sensorScaleModeName),
           "the sensor's scale against the robot's moves: auto corrects it beyond its noise (a full "
           "stretch when >= 3 non-coplanar moves show one), uniform only a factor, fixed keeps the rigid "
           "model and fails when the data disagree");
  t.number("sensor_sigma_mm", [](auto& o) -> auto& { return o.noise.sensor_sigma_mm; },
           "expected noise of a marker position (prior; the solve also measures it), mm");
  t.number("robot_sigma_mm", [](auto& o) -> auto& { return o.noise.robot_sigma_mm; },
           "expected robot positioning noise, mm");
  t.number("contact_sigma_mm", [](auto& o) -> auto& { return o.noise.contact_sigma_mm; },
           "expected noise of a touched position, mm");
  return t;
}

StageTable<ReportOptions> reportFields() {
  StageTable<ReportOptions> t;
  t.flag("html", member(&ReportOptions::html), "also write report.html");
  t.number("tolerance_mm", member(&ReportOptions::tolerance_mm),
           "the verdict's tolerance on every check's error, mm; 0: 3 x the checks' expected error (--tolerance)");
  return t;
}

/// A stage: its options struct in PipelineConfig (`stage`) seen through that struct's table.
template <typename Options>
StageSpec bindStage(std::string name, std::string help, bool per_capture, Options PipelineConfig::*stage,
                    const StageTable<Options>& table) {
  StageSpec spec{std::move(name), std::move(help), per_capture, {}};
  for (const auto& row : table.options()) spec.params.push_back(within(row, stage));
  return spec;
}

std::vector<StageSpec> makeRegistry() {
  std::vector<StageSpec> stages;
  stages.push_back(bindStage("load", "read each capture's organized cloud and image", true, &PipelineConfig::load,
                             loadFields()));
  stages.push_back(bindStage("segment",
                             "find the planar segments of the organized cloud: where the markers are looked for first "
                             "(then in the whole image) and what the board's plane is cross-checked with",
                             true, &PipelineConfig::segment, segmentFields()));
  stages.push_back(bindStage("extract", "find the markers in the image to sub-pixel precision", true,
                             &PipelineConfig::extract, extractFields()));
  stages.push_back(bindStage("plane",
                             "fit the board's plane to the cloud at and around the markers found (robustly, with a "
                             "band that follows the measured noise)",
                             true, &PipelineConfig::plane, planeFields()));
  stages.push_back(bindStage("interpolate", "read each marker's 3D position from the organized cloud", true,
                             &PipelineConfig::interpolate, interpolateFields()));
  stages.push_back(bindStage("solve", "compute tool_T_sensor from the markers, the moves and the contacts", false,
                             &PipelineConfig::solve, solveFields()));
  stages.push_back(bindStage("report", "write calibration.yaml, report.json and report.html", false,
                             &PipelineConfig::report, reportFields()));
  return stages;
}

std::string stageList() {
  std::vector<std::string> names;
  for (const auto& s : stageRegistry()) names.push_back(s.name);
  return joinNames(names, ", ", ", ");
}

std::string paramList(const StageSpec& stage) {
  std::vector<std::string> names;
  for (const auto& p : stage.params) names.push_back(p.name);
  return joinNames(names, ", ", ", ");
}

/// The parameter `stage.param`, or a ConfigError beginning with `origin` naming what exists.
const ParamSpec& lookup(const std::string& stage, const std::string& param, const std::string& origin) {
  const StageSpec* spec = findStage(stage);
  if (!spec) throw ConfigError(origin + ": unknown stage '" + stage + "'; the stages are " + stageList());
  const ParamSpec* p = spec->param(param);
  if (!p) {
    throw ConfigError(origin + ": stage '" + stage + "' has no parameter '" + param + "'; its parameters are " +
                      paramList(*spec));
  }
  return *p;
}

}  // namespace

const std::vector<StageSpec>& stageRegistry() {
  static const std::vector<StageSpec> registry = makeRegistry();
  return registry;
}

const StageSpec* findStage(const std::string& name) {
  for (const auto& s : stageRegistry()) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

std::string parameterHelp(bool pipeline_file) {
  std::ostringstream out;
  out << "Pipeline parameters (--set stage.param=value"
      << (pipeline_file ? ", or a --pipeline file of format gantrycal-pipeline/1" : "") << "):\n";
  for (const auto& stage : stageRegistry()) {
    out << "  " << stage.name << ": " << stage.help << (stage.per_capture ? " (per capture)" : "") << "\n";
    for (const auto& p : stage.params) {
      out << "    " << stage.name << "." << p.name << " = " << p.default_value << "  [" << p.type_name << "]\n"
          << "        " << p.help << "\n";
    }
  }
  return out.str();
}

void PipelineConfig::set(const std::string& stage, const std::string& param, const std::string& value,
                         const std::string& origin) {
  const ParamSpec& p = lookup(stage, param, origin);
  if (const Refusal why = p.set(*this, {value})) {
    throw ConfigError(origin + ": '" + stage + "." + param + "' = '" + value + "': " + *why);
  }
}

void PipelineConfig::set(const std::string& assignment) {
  const auto eq = assignment.find('=');
  const auto dot = assignment.find('.');
  if (eq == std::string::npos || dot == std::string::npos || dot > eq) {
    throw ConfigError("--set '" + assignment + "': expected stage.param=value, e.g. --set interpolate.method=area_ratio");
  }
  set(assignment.substr(0, dot), assignment.substr(dot + 1, eq - dot - 1), assignment.substr(eq + 1),
      "--set " + assignment);
}

PipelineConfig PipelineConfig::fromYaml(const std::string& text, const std::filesystem::path& file) {
  const auto r = YamlReader::throwing<ConfigError>(file);
  const YAML::Node root = r.load(text);  // const: a look-up of a missing key must not insert it
  if (!root.IsMap()) r.failFile("expected 'format: gantrycal-pipeline/1' and 'stages:'");
  r.expectUniqueKeys(root, "");
  for (const auto& kv : root) {
    const std::string key = kv.first.Scalar();
    if (key != "format" && key != "stages") {
      r.fail(kv.first, "", "unknown key '" + key + "'; the keys allowed here are: format, stages");
    }
  }
  const YAML::Node format = root["format"];
  if (!format) r.fail(root, "format", "missing; a pipeline file starts with 'format: gantrycal-pipeline/1'");
  if (r.string(format, "format") != "gantrycal-pipeline/1") {
    r.fail(format, "format", "must be gantrycal-pipeline/1, got '" + format.Scalar() + "'");
  }
  PipelineConfig config;
  const YAML::Node stages = root["stages"];
  if (!stages || stages.IsNull()) return config;
  r.expectSequence(stages, "stages", "'- stage: NAME' entries");
  int last_order = -1;
  for (std::size_t i = 0; i < stages.size(); ++i) {
    const YAML::Node entry = stages[i];
    const std::string path = "stages[" + std::to_string(i) + "]";
    if (!entry.IsMap()) r.fail(entry, path, "each entry of 'stages' needs 'stage: NAME', got " + r.describe(entry));
    r.expectUniqueKeys(entry, path);
    const std::string name = r.string(r.required(entry, path, "stage"), path + ".stage");
    const StageSpec* spec = findStage(name);
    if (!spec) r.fail(entry["stage"], path + ".stage", "unknown stage '" + name + "'; the stages are " + stageList());
    const int order = static_cast<int>(spec - stageRegistry().data());
    if (order <= last_order) {
      r.fail(entry["stage"], path + ".stage",
             "stage '" + name + "' is out of order or repeated; the stages run as " + stageList());
    }
    last_order = order;
    for (const auto& kv : entry) {
      const std::string param = kv.first.Scalar();
      if (param == "stage") continue;
      const std::string key = path + "." + param;
      if (!kv.second.IsScalar()) r.fail(kv.second, key, "must be a single value, got " + r.describe(kv.second));
      // set() checks the parameter's name and type; its message starts with where the value is.
      config.set(name, param, kv.second.Scalar(),
                 file.string() + ":" + std::to_string(kv.first.Mark().line + 1) + ": '" + key + "'");
    }
  }
  return config;
}

PipelineConfig PipelineConfig::fromFile(const std::filesystem::path& file) {
  std::string text;
  try {
    text = readFile(file);
  } catch (const std::runtime_error& e) {
    throw ConfigError(e.what());
  }
  return fromYaml(text, file);
}

std::string PipelineConfig::text(const std::string& stage, const std::string& param) const {
  return lookup(stage, param, "pipeline parameter " + stage + "." + param).get(*this);
}
bool PipelineConfig::flag(const std::string& stage, const std::string& param) const {
  return text(stage, param) == "true";
}
int PipelineConfig::integer(const std::string& stage, const std::string& param) const {
  return std::stoi(text(stage, param));
}
double PipelineConfig::number(const std::string& stage, const std::string& param) const {
  return std::stod(text(stage, param));
}

std::map<std::string, std::map<std::string, std::string>> PipelineConfig::values() const {
  std::map<std::string, std::map<std::string, std::string>> out;
  for (const auto& stage : stageRegistry()) {
    auto& params = out[stage.name];
    for (const auto& p : stage.params) params[p.name] = p.get(*this);
  }
  return out;
}

std::string PipelineConfig::toYaml() const {
  YAML::Emitter out;
  out << YAML::BeginMap << YAML::Key << "format" << YAML::Value << "gantrycal-pipeline/1";
  out << YAML::Key << "stages" << YAML::Value << YAML::BeginSeq;
  for (const auto& stage : stageRegistry()) {
    out << YAML::BeginMap << YAML::Key << "stage" << YAML::Value << stage.name;
    for (const auto& p : stage.params) out << YAML::Key << p.name << YAML::Value << p.get(*this);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace gantrycal::pipeline
