// gantrycal: calibrates a 3D structured-light sensor carried by a gantry (translation-only) robot.
#include "commands.h"

#include <pcl/console/print.h>
#include <spdlog/spdlog.h>

#include <exception>
#include <iostream>
#include <vector>

int main(int argc, char** argv) {
  using namespace gantrycal::app;
  CLI::App root{
      "gantrycal: hand-eye calibration of a 3D structured-light sensor on a gantry robot.\n"
      "Examples:\n"
      "  gantrycal calibrate samples/demo\n"
      "  gantrycal validate samples/demo\n"
      "  gantrycal inspect samples/demo --out /tmp/inspect\n"
      "  gantrycal regress samples/regression\n"
      "  gantrycal simulate /tmp/sim --seed 7 --pattern circles\n",
      "gantrycal"};
  root.require_subcommand(1);
  root.set_version_flag("--version", "gantrycal 0.1.0");
  bool quiet = false;
  bool verbose = false;
  root.add_flag("-q,--quiet", quiet, "Print errors only");
  root.add_flag("-v,--verbose", verbose, "Print what each step does");

  const std::vector<Command> commands{addCalibrateCommand(root), addValidateCommand(root),
                                      addInspectCommand(root),   addBatchCommand(root),
                                      addRegressCommand(root),   addSimulateCommand(root)};

  try {
    root.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = root.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
  }
  spdlog::set_pattern("%v");
  // gantrycal reports PCL's read errors in its own words; PCL's console lines would only repeat them.
  pcl::console::setVerbosityLevel(verbose ? pcl::console::L_WARN : pcl::console::L_ALWAYS);
  spdlog::set_level(quiet ? spdlog::level::err : verbose ? spdlog::level::debug : spdlog::level::info);

  try {
    for (const auto& command : commands) {
      if (command.app->parsed()) return command.run();
    }
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
  return kExitBadInput;
}
