// gantrycal export CALIBRATION: the transform of a calibration.yaml in the notation of the system
// it goes into (docs/outputs.md, "gantrycal export").
#include "commands.h"

#include <gantrycal/pipeline/export.h>

#include <iostream>
#include <memory>
#include <string>

namespace gantrycal::app {

namespace {
struct ExportArgs {
  std::string calibration;
  std::string format = "yaml";
  bool inverse = false;
  std::string parent;
  std::string child;
  std::string base_frame;
  bool rigid_part = false;
};
}  // namespace

Command addExportCommand(CLI::App& root) {
  auto* cmd = root.add_subcommand(
      "export",
      "Print the transform of a calibration.yaml in the notation of the system it goes into, on\n"
      "standard output and nothing else (notes on standard error). Formats and their conventions:\n"
      "docs/outputs.md. --inverse prints the opposite direction (sensor_T_tool).\n"
      "Examples:\n"
      "  gantrycal export result/calibration.yaml --format tf2 --parent tool0 --child camera_link\n"
      "  gantrycal export result/calibration.yaml --format kuka --inverse");
  auto a = std::make_shared<ExportArgs>();
  cmd->add_option("CALIBRATION", a->calibration, "A calibration.yaml written by gantrycal calibrate")->required();
  cmd->add_option("--format", a->format, "One of: " + pipeline::exportFormatList())
      ->check(pipeline::checkExportFormat)
      ->capture_default_str();
  cmd->add_flag("--inverse", a->inverse, "The inverse transform (sensor_T_tool, sensor_T_base)");
  cmd->add_option("--parent", a->parent,
                  "Name of the parent frame (default tool, or base for eye_to_hand; the sensor's with --inverse)");
  cmd->add_option("--child", a->child,
                  std::string("Name of the child frame (default sensor, for tf2 and easy_handeye2 ") +
                      pipeline::kSensorOpticalFrame +
                      "; tool or base with --inverse). For tf2 the sensor's frame (the child; the parent with "
                      "--inverse) must be the frame_id of the sensor's point clouds (their optical frame), or tf2 "
                      "puts them elsewhere");
  cmd->add_option("--base-frame", a->base_frame,
                  "easy_handeye2: its robot_base_frame for an eye_in_hand calibration (default base; for eye_to_hand "
                  "it is --parent)");
  cmd->add_flag("--rigid-part", a->rigid_part,
                "A calibration with a sensor_correction: write the rigid part in a notation that cannot hold the "
                "correction (every one but yaml), with a comment in the file saying what it leaves out; without it "
                "such an export is refused");

  auto run = [a]() -> int {
    try {
      const pipeline::CalibrationFile c = pipeline::loadCalibrationFile(a->calibration);
      pipeline::ExportOptions options;
      options.format = *pipeline::parseExportFormat(a->format);
      options.inverse = a->inverse;
      options.parent = a->parent;
      options.child = a->child;
      options.base_frame = a->base_frame;
      options.rigid_part = a->rigid_part;
      const pipeline::ExportResult out = pipeline::exportCalibration(c, options);
      for (const auto& note : out.notes) std::cerr << "note: " << note << "\n";
      std::cout << out.text << std::flush;
      return kExitOk;
    } catch (const pipeline::CalibrationFileError& e) {
      std::cerr << "error: " << e.what() << "\n";
    } catch (const std::invalid_argument& e) {
      std::cerr << "error: " << e.what() << "\n";
    }
    return kExitBadInput;
  };
  return {cmd, run};
}

}  // namespace gantrycal::app
