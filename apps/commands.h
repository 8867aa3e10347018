#pragma once
// The gantrycal sub-commands. Each add*Command() registers its CLI11 sub-command on `root` and
// returns it with the function that runs it once parsing succeeded; that function returns the
// exit code (0 success, 1 calibration not possible from this data, 2 bad input; docs/outputs.md).
#include <CLI/CLI.hpp>

#include <functional>

namespace gantrycal::app {

struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

Command addSimulateCommand(CLI::App& root);
Command addValidateCommand(CLI::App& root);

/// Exit codes (docs/outputs.md).
inline constexpr int kExitOk = 0;
inline constexpr int kExitNotPossible = 1;
inline constexpr int kExitBadInput = 2;

}  // namespace gantrycal::app
