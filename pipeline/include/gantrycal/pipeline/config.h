#pragma once
// The pipeline configuration: the stages in their order, each with typed parameters.
//
//   format: gantrycal-pipeline/1
//   stages:
//     - stage: segment
//       distance_threshold_mm: 1.5
//     - stage: interpolate
//       method: area_ratio
//
// Every stage and parameter has a built-in default (the stage classes' own defaults), so no file
// is needed; a file overrides some, and `--set stage.param=value` overrides a file. Unknown stages
// or parameters, and values of the wrong type, are errors naming the file and the line.
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace gantrycal::pipeline {

enum class ParamType { boolean, integer, number, choice, text };

/// One parameter of a stage, with its default (as text, the canonical form of its type).
struct ParamSpec {
  std::string name;
  ParamType type = ParamType::number;
  std::string default_value;
  std::string help;                  ///< what it does, with its unit
  std::vector<std::string> choices;  ///< for ParamType::choice
};

/// A stage of the registry: its name, what it does and its parameters.
struct StageSpec {
  std::string name;
  std::string help;
  bool per_capture = false;  ///< runs once per capture (in parallel) rather than once per dataset
  std::vector<ParamSpec> params;

  const ParamSpec* param(const std::string& param_name) const;
};

/// The stages gantrycal runs, in order: load, segment, extract, interpolate, solve, report.
const std::vector<StageSpec>& stageRegistry();
const StageSpec* findStage(const std::string& name);

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The parameters actually used, stage by stage (always complete: defaults filled in).
class PipelineConfig {
 public:
  /// The built-in defaults.
  PipelineConfig();

  /// Reads a pipeline file over the defaults; throws ConfigError naming the file and line.
  static PipelineConfig fromFile(const std::filesystem::path& file);
  static PipelineConfig fromYaml(const std::string& text, const std::filesystem::path& file);

  /// Applies "stage.param=value"; throws ConfigError naming the setting.
  void set(const std::string& assignment);
  /// Sets one parameter, checking its type; `origin` names where the value came from.
  void set(const std::string& stage, const std::string& param, const std::string& value,
           const std::string& origin);

  bool flag(const std::string& stage, const std::string& param) const;
  int integer(const std::string& stage, const std::string& param) const;
  double number(const std::string& stage, const std::string& param) const;
  const std::string& text(const std::string& stage, const std::string& param) const;

  /// The whole configuration as a pipeline file (format gantrycal-pipeline/1), every value.
  std::string toYaml() const;
  /// stage -> param -> value text, in registry order of stages.
  const std::map<std::string, std::map<std::string, std::string>>& values() const { return values_; }

 private:
  const std::string& raw(const std::string& stage, const std::string& param) const;
  std::map<std::string, std::map<std::string, std::string>> values_;
};

}  // namespace gantrycal::pipeline
