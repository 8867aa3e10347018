#pragma once
// The simulator: renders what a structured-light sensor on a gantry head sees and writes a
// dataset (docs/dataset-format.md) plus its ground truth `truth.yaml` (truth.h). The project's own
// source of ground truth and the generator of samples/. Deterministic for a seed: the same options
// give byte-identical files. What is modelled, and how: docs/simulator.md.
//
// Frames: base Z up (mm), table top at base z = table_z_mm; the tool (TCP) only translates
// (base_R_tool = I); the sensor frame is the pinhole camera's (x = image +u, y = image +v, z along
// the optical axis), p_base = r_k + tool_R_sensor * p_sensor + tool_t_sensor with r_k the TCP.
// The options, their table and the presets: simulator_options.h.
#include <gantrycal/pipeline/dataset.h>
#include <gantrycal/pipeline/simulator_options.h>
#include <gantrycal/pipeline/truth.h>

#include <Eigen/Core>

#include <filesystem>
#include <string>
#include <vector>

namespace gantrycal::pipeline {

/// Checks the options on their own and with the scene they make (every marker visible in every
/// capture, grid axes along image +u / +v); throws std::invalid_argument saying what is wrong
/// and how to fix it.
void validateSimulatorOptions(const SimulatorOptions& options);

/// What simulateDataset() made.
struct SimulationResult {
  Dataset dataset;                     ///< as written to dataset.yaml
  Truth truth;                         ///< as written to truth.yaml
  std::filesystem::path dataset_file;
  std::filesystem::path truth_file;
  std::vector<std::string> warnings;   ///< e.g. clutter that found no free place
  double seconds = 0.0;
};

/// Renders the captures and writes `out_dir`/dataset.yaml, captures/NN_<id>.pcd (+ .png),
/// truth.yaml. Refuses (std::invalid_argument) a non-empty `out_dir` unless options.overwrite;
/// bad options throw std::invalid_argument, unwritable files std::runtime_error.
SimulationResult simulateDataset(const SimulatorOptions& options, const std::filesystem::path& out_dir);

}  // namespace gantrycal::pipeline
