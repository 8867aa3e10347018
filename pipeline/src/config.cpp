// Pipeline configuration: the stage registry and the pipeline file (gantrycal-pipeline/1).
#include <gantrycal/pipeline/config.h>

#include <gantrycal/calib/hand_eye.h>
#include <gantrycal/filters/board_segmentation.h>
#include <gantrycal/filters/marker_extraction.h>
#include <gantrycal/filters/marker_interpolation.h>
#include <gantrycal/pipeline/file_io.h>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <sstream>

namespace gantrycal::pipeline {

const ParamSpec* StageSpec::param(const std::string& param_name) const {
  for (const auto& p : params) {
    if (p.name == param_name) return &p;
  }
  return nullptr;
}

namespace {

std::string num(double v) { return fmt::format("{:g}", v); }

std::vector<StageSpec> makeRegistry() {
  // Defaults come from the stage classes themselves, so the registry cannot drift from them.
  const BoardSegmentation<pcl::PointXYZ> seg;
  const MarkerExtraction<pcl::PointXYZ> ext;
  const MarkerInterpolation<pcl::PointXYZ> interp;
  const calib::SolveOptions solve;
  std::vector<StageSpec> stages;
  stages.push_back({"load", "read each capture's organized cloud and image", true,
                    {{"cloud_units", ParamType::choice, "dataset",
                      "unit of x y z in the PCD files; 'dataset' takes sensor.cloud_units of dataset.yaml",
                      {"dataset", "mm", "m", "auto"}}}});
  stages.push_back(
      {"segment", "find the board's plane in the organized cloud", true,
       {{"distance_threshold_mm", ParamType::number, num(seg.getDistanceThresholdMm()),
         "sample-consensus inlier distance to the plane, mm", {}},
        {"max_iterations", ParamType::integer, std::to_string(seg.getMaxIterations()),
         "sample-consensus iterations per plane", {}},
        {"max_depth_jump_mm", ParamType::number, num(seg.getMaxDepthJumpMm()),
         "points differing from a grid neighbour by more than this are flying pixels, mm", {}},
        {"max_planes", ParamType::integer, std::to_string(seg.getMaxPlanes()),
         "planes examined before giving up", {}},
        {"min_board_size_mm", ParamType::number, "0",
         "smallest board extent accepted, mm; 0: 0.8 x the smaller extent of the dataset's marker grid "
         "(keeps box tops of clutter from being taken for the board)", {}}}});
  stages.push_back(
      {"extract", "find the markers in the image to sub-pixel precision", true,
       {{"polarity", ParamType::choice, "auto", "print polarity; auto tries both",
         {"auto", "dark_on_light", "light_on_dark"}},
        {"region_margin_px", ParamType::integer, std::to_string(ext.getRegionMarginPx()),
         "margin around the board region searched, px", {}},
        {"coarse_max_pixels", ParamType::number, num(ext.getCoarseMaxPixels()),
         "above this many pixels the detector runs on a downscaled copy first", {}},
        {"min_charuco_corners", ParamType::integer, std::to_string(ext.getMinCharucoCorners()),
         "ChArUco: fewest corners accepted", {}}}});
  stages.push_back(
      {"interpolate", "read each marker's 3D position from the organized cloud", true,
       {{"method", ParamType::choice, std::string(toString(interp.getMethod())),
         "ray_plane: the viewing ray meets the board plane; area_ratio: the published bilinear "
         "interpolation of the four neighbours",
         {"ray_plane", "area_ratio"}},
        {"ray_radius_px", ParamType::number, num(interp.getRayRadiusPx()),
         "ray_plane: radius of the disc of points the ray is fitted to, px", {}},
        {"max_ray_radius_px", ParamType::number, num(interp.getMaxRayRadiusPx()),
         "ray_plane: largest radius the disc grows to over holes, px", {}},
        {"min_ray_points", ParamType::integer, std::to_string(interp.getMinRayPoints()),
         "ray_plane: fewest valid points to model a ray", {}}}});
  stages.push_back(
      {"solve", "compute tool_T_sensor from the markers, the moves and the contacts", false,
       {{"method", ParamType::choice, "procrustes",
         "procrustes: every capture pair (ours); paper: the published two-move construction",
         {"procrustes", "paper"}},
        {"loss", ParamType::choice, calib::robustLossName(solve.loss), "robust loss against outlier markers",
         {"huber", "tukey", "none"}},
        {"refine", ParamType::boolean, solve.refine ? "true" : "false",
         "joint nonlinear refinement (Ceres) after the closed forms", {}},
        {"accept_best_effort", ParamType::boolean, solve.accept_best_effort ? "true" : "false",
         "when contacts disagree, return a best-effort translation (marked as such) instead of failing", {}},
        {"compensate_axes", ParamType::boolean, solve.compensate_axes ? "true" : "false",
         "with >= 3 non-coplanar moves, correct the gantry's axis scale and squareness errors", {}},
        {"sensor_sigma_mm", ParamType::number, num(solve.noise.sensor_sigma_mm),
         "expected noise of a marker position (prior; the solve also measures it), mm", {}},
        {"robot_sigma_mm", ParamType::number, num(solve.noise.robot_sigma_mm), "expected robot positioning noise, mm", {}},
        {"contact_sigma_mm", ParamType::number, num(solve.noise.contact_sigma_mm),
         "expected noise of a touched position, mm", {}}}});
  stages.push_back({"report", "write calibration.yaml, report.json and report.html", false,
                    {{"html", ParamType::boolean, "true", "also write report.html", {}}}});
  return stages;
}

bool parseBool(const std::string& v, bool& out) {
  if (v == "true" || v == "yes" || v == "on" || v == "1") { out = true; return true; }
  if (v == "false" || v == "no" || v == "off" || v == "0") { out = false; return true; }
  return false;
}

/// The canonical text of `value` for `spec`, or an explanation of why it does not fit.
std::optional<std::string> canonical(const ParamSpec& spec, const std::string& value, std::string& why) {
  switch (spec.type) {
    case ParamType::boolean: {
      bool b = false;
      if (!parseBool(value, b)) { why = "expected true or false"; return std::nullopt; }
      return std::string(b ? "true" : "false");
    }
    case ParamType::integer: {
      std::size_t used = 0;
      long long v = 0;
      try { v = std::stoll(value, &used); } catch (const std::exception&) { used = 0; }
      if (used == 0 || used != value.size()) { why = "expected a whole number"; return std::nullopt; }
      if (v < 0) { why = "must not be negative"; return std::nullopt; }
      return std::to_string(v);
    }
    case ParamType::number: {
      std::size_t used = 0;
      double v = 0;
      try { v = std::stod(value, &used); } catch (const std::exception&) { used = 0; }
      if (used == 0 || used != value.size() || !std::isfinite(v)) { why = "expected a number"; return std::nullopt; }
      if (v < 0) { why = "must not be negative"; return std::nullopt; }
      return num(v);
    }
    case ParamType::choice: {
      for (const auto& c : spec.choices) {
        if (c == value) return value;
      }
      std::string list;
      for (const auto& c : spec.choices) list += (list.empty() ? "" : ", ") + c;
      why = "expected one of " + list;
      return std::nullopt;
    }
    case ParamType::text: return value;
  }
  return std::nullopt;
}

std::string stageList() {
  std::string list;
  for (const auto& s : stageRegistry()) list += (list.empty() ? "" : ", ") + s.name;
  return list;
}

std::string paramList(const StageSpec& stage) {
  std::string list;
  for (const auto& p : stage.params) list += (list.empty() ? "" : ", ") + p.name;
  return list;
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

PipelineConfig::PipelineConfig() {
  for (const auto& stage : stageRegistry()) {
    auto& params = values_[stage.name];
    for (const auto& p : stage.params) params[p.name] = p.default_value;
  }
}

void PipelineConfig::set(const std::string& stage, const std::string& param, const std::string& value,
                         const std::string& origin) {
  const StageSpec* spec = findStage(stage);
  if (!spec) throw ConfigError(origin + ": unknown stage '" + stage + "'; the stages are " + stageList());
  const ParamSpec* p = spec->param(param);
  if (!p) {
    throw ConfigError(origin + ": stage '" + stage + "' has no parameter '" + param + "'; its parameters are " +
                      paramList(*spec));
  }
  std::string why;
  const auto v = canonical(*p, value, why);
  if (!v) throw ConfigError(origin + ": '" + stage + "." + param + "' = '" + value + "': " + why);
  values_[stage][param] = *v;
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
  auto where = [&](const YAML::Node& n) {
    return file.string() + (n.IsDefined() ? ":" + std::to_string(n.Mark().line + 1) : std::string());
  };
  YAML::Node loaded;
  try {
    loaded = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(file.string() + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
  const YAML::Node root = loaded;
  if (!root.IsMap()) throw ConfigError(file.string() + ": expected 'format: gantrycal-pipeline/1' and 'stages:'");
  for (const auto& kv : root) {
    const std::string key = kv.first.Scalar();
    if (key != "format" && key != "stages") {
      throw ConfigError(where(kv.first) + ": unknown key '" + key + "'; a pipeline file has format and stages");
    }
  }
  if (!root["format"] || root["format"].Scalar() != "gantrycal-pipeline/1") {
    throw ConfigError(where(root["format"] ? root["format"] : root) + ": 'format' must be gantrycal-pipeline/1");
  }
  PipelineConfig config;
  const YAML::Node stages = root["stages"];
  if (!stages) return config;
  if (!stages.IsSequence()) throw ConfigError(where(stages) + ": 'stages' must be a list of '- stage: NAME' entries");
  int last_order = -1;
  for (const auto& entry : stages) {
    if (!entry.IsMap() || !entry["stage"] || !entry["stage"].IsScalar()) {
      throw ConfigError(where(entry) + ": each entry of 'stages' needs 'stage: NAME'");
    }
    const std::string name = entry["stage"].Scalar();
    const StageSpec* spec = findStage(name);
    if (!spec) throw ConfigError(where(entry["stage"]) + ": unknown stage '" + name + "'; the stages are " + stageList());
    const int order = static_cast<int>(spec - stageRegistry().data());
    if (order <= last_order) {
      throw ConfigError(where(entry["stage"]) + ": stage '" + name + "' is out of order or repeated; the stages run as " +
                        stageList());
    }
    last_order = order;
    for (const auto& kv : entry) {
      const std::string param = kv.first.Scalar();
      if (param == "stage") continue;
      if (!kv.second.IsScalar()) {
        throw ConfigError(where(kv.second) + ": '" + name + "." + param + "' must be a single value");
      }
      config.set(name, param, kv.second.Scalar(), where(kv.first));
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

const std::string& PipelineConfig::raw(const std::string& stage, const std::string& param) const {
  const auto s = values_.find(stage);
  if (s != values_.end()) {
    const auto p = s->second.find(param);
    if (p != s->second.end()) return p->second;
  }
  throw std::logic_error("gantrycal: no pipeline parameter " + stage + "." + param);
}

bool PipelineConfig::flag(const std::string& stage, const std::string& param) const {
  return raw(stage, param) == "true";
}
int PipelineConfig::integer(const std::string& stage, const std::string& param) const {
  return std::stoi(raw(stage, param));
}
double PipelineConfig::number(const std::string& stage, const std::string& param) const {
  return std::stod(raw(stage, param));
}
const std::string& PipelineConfig::text(const std::string& stage, const std::string& param) const {
  return raw(stage, param);
}

std::string PipelineConfig::toYaml() const {
  YAML::Emitter out;
  out << YAML::BeginMap << YAML::Key << "format" << YAML::Value << "gantrycal-pipeline/1";
  out << YAML::Key << "stages" << YAML::Value << YAML::BeginSeq;
  for (const auto& stage : stageRegistry()) {
    out << YAML::BeginMap << YAML::Key << "stage" << YAML::Value << stage.name;
    for (const auto& p : stage.params) out << YAML::Key << p.name << YAML::Value << values_.at(stage.name).at(p.name);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace gantrycal::pipeline
