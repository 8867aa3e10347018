#pragma once
// The gantrycal sub-commands. Each add*Command() registers its CLI11 sub-command on `root` and
// returns it with the function that runs it once parsing succeeded; that function returns the
// exit code (0 success, 1 calibration not possible from this data, 2 bad input; docs/outputs.md).
#include <gantrycal/pipeline/exit_codes.h>

#include <CLI/CLI.hpp>

#include <functional>

namespace gantrycal::app {

struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

Command addAssistCommand(CLI::App& root);
Command addBatchCommand(CLI::App& root);
Command addCalibrateCommand(CLI::App& root);
Command addExportCommand(CLI::App& root);
Command addInspectCommand(CLI::App& root);
Command addLocateCommand(CLI::App& root);
Command addRegressCommand(CLI::App& root);
Command addSimulateCommand(CLI::App& root);
Command addValidateCommand(CLI::App& root);

/// `gantrycal calibrate DATASET --out OUT` with every other option at its default: the summary
/// printed, the outputs written; returns the exit code.
int calibrateDataset(const std::string& dataset, const std::string& out);

using pipeline::kExitBadInput;
using pipeline::kExitNotPossible;
using pipeline::kExitOk;

}  // namespace gantrycal::app
