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
// Each stage has an options struct with in-class defaults (LoadOptions, the filters' stage
// options, calib::SolveOptions, ReportOptions), so no file is needed; PipelineConfig holds one of
// each. One option table per options struct (option_table.h) binds a parameter's name to its
// field, with its type, help and allowed values; that table (seen through stageRegistry()) is the
// only place names are read or written: `--set stage.param=value`, pipeline files, the
// configuration echoed in report.json / report.html and `--help`. A file overrides some defaults, and `--set` overrides a
// file. Unknown stages, parameters or choices, and values of the wrong type, are ConfigErrors
// naming where they came from (the file and line, or the --set) and what is allowed.
#include <gantrycal/calib/eye_in_hand/hand_eye.h>
#include <gantrycal/filters/board_plane_estimation.h>
#include <gantrycal/filters/plane_segmentation.h>
#include <gantrycal/filters/marker_extraction.h>
#include <gantrycal/filters/marker_interpolation.h>
#include <gantrycal/filters/units.h>
#include <gantrycal/pipeline/option_table.h>

#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace gantrycal::pipeline {

/// The load stage's parameters.
struct LoadOptions {
  /// Unit of x y z in the PCD files; nullopt ("dataset"): sensor.cloud_units of dataset.yaml.
  std::optional<filters::CloudUnits> cloud_units;
  /// Check that each PCD / PLY cloud is in its sensor's camera frame (filters/cloud_frame.h); a
  /// cloud that is not (mirrored, behind the sensor, moved into another frame) is refused.
  bool verify_frame = true;
  /// Check that a given image is pixel-aligned with the cloud's own intensity or colour
  /// (filters/image_registration.h); a shifted or mirrored one is refused.
  bool verify_image = true;
};

/// The report stage's parameters.
struct ReportOptions {
  bool html = true;  ///< also write report.html
  /// The verdict's tolerance on the checks' error, mm; 0: 3 x the checks' expected error
  /// (SolveResult::check_expected_mm). `calibrate --tolerance` / `batch --tolerance`.
  double tolerance_mm = 0.0;
};

/// A bad name or value in a pipeline file or a --set: the user's input (exit 2).
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The parameters actually used, stage by stage, typed (always complete: defaults filled in).
struct PipelineConfig {
  LoadOptions load;
  filters::PlaneSegmentationOptions segment;
  filters::MarkerExtractionOptions extract;
  filters::BoardPlaneEstimationOptions plane;
  filters::MarkerInterpolationOptions interpolate;
  calib::SolveOptions solve;
  ReportOptions report;

  /// Reads a pipeline file over the defaults; throws ConfigError naming the file and line.
  static PipelineConfig fromFile(const std::filesystem::path& file);
  static PipelineConfig fromYaml(const std::string& text, const std::filesystem::path& file);

  /// Applies "stage.param=value"; throws ConfigError naming the setting.
  void set(const std::string& assignment);
  /// Sets one parameter by name, checking its type; `origin` names where the value came from.
  void set(const std::string& stage, const std::string& param, const std::string& value,
           const std::string& origin);

  /// One parameter by name, in its canonical text (as echoed in reports); for tools and tests,
  /// code reads the typed fields. Throws ConfigError for an unknown stage or parameter.
  std::string text(const std::string& stage, const std::string& param) const;
  bool flag(const std::string& stage, const std::string& param) const;
  int integer(const std::string& stage, const std::string& param) const;
  double number(const std::string& stage, const std::string& param) const;

  /// The whole configuration as a pipeline file (format gantrycal-pipeline/1), every value.
  std::string toYaml() const;
  /// stage -> param -> value text (the configuration echoed in report.json).
  std::map<std::string, std::map<std::string, std::string>> values() const;
};

/// What a stage parameter takes: boolean, integer, number or choice (the stages use no other
/// OptionKind).
using ParamType = OptionKind;

/// One parameter of a stage: a row of its options struct's option table (option_table.h), bound
/// to that struct in a PipelineConfig. `type_name` is "true|false", "whole number", "number" or
/// the choices joined by '|', for --help; `get` gives the field's value in canonical text
/// (booleans true/false, numbers as "{:g}"), `default_value` the options struct's default in it;
/// `set` parses a value into the field, or returns why it does not fit (nothing written).
using ParamSpec = Option<PipelineConfig>;

/// A stage of the registry: its name, what it does and its parameters.
struct StageSpec {
  std::string name;
  std::string help;
  bool per_capture = false;  ///< runs once per capture (in parallel) rather than once per dataset
  std::vector<ParamSpec> params;

  const ParamSpec* param(const std::string& param_name) const;
};

/// The stages gantrycal runs, in order: load, segment, extract, plane, interpolate, solve, report.
const std::vector<StageSpec>& stageRegistry();
const StageSpec* findStage(const std::string& name);

/// Every stage and parameter with its type, default, allowed values and help: the text `--help`
/// shows for --set (and --pipeline, named only for a command that has it: `pipeline_file`).
std::string parameterHelp(bool pipeline_file = false);

}  // namespace gantrycal::pipeline
