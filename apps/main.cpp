// gantrycal: calibrates a 3D structured-light sensor carried by a gantry (translation-only) robot.
#include "commands.h"

#include <pcl/console/print.h>
#include <spdlog/spdlog.h>

#include <exception>
#include <iostream>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using gantrycal::app::Command;

/// "calibrate, validate, ..." in the order they were registered.
std::string commandNames(const std::vector<Command>& commands) {
  std::string names;
  for (const auto& c : commands) names += (names.empty() ? "" : ", ") + c.app->get_name();
  return names;
}

/// The first word on the command line that was taken for neither an option nor a command, when
/// no command was recognised: what the user meant as the command. Empty when there is none.
std::string unknownCommand(const CLI::App& root) {
  if (!root.get_subcommands().empty()) return {};
  for (const auto& word : root.remaining()) {
    if (!word.empty() && word[0] != '-') return word;
  }
  return {};
}

/// A global flag given before the command is handed to the command's own flag of that name, so
/// `gantrycal --json calibrate D` and `gantrycal calibrate D --json` mean the same. Returns false
/// when the command has no such flag.
bool forwardFlag(const CLI::App& root, const std::string& name, const Command& command) {
  if (root.get_option(name)->count() == 0) return true;
  CLI::Option* own = command.app->get_option_no_throw(name);
  if (own == nullptr) return false;
  if (own->count() == 0) {
    own->add_result("true");
    own->run_callback();
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace gantrycal::app;
#if defined(__GLIBC__)
  // Each capture's large blocks (its cloud, the file's decoded data: 20-80 MB) are allocated and
  // freed once per capture. glibc raises its mmap threshold to the size of the largest block freed
  // (mallopt(3), M_MMAP_THRESHOLD, dynamic up to 32 MiB), so from the second capture on they came
  // from the heap, which keeps what is freed: the peak grew with every capture. A fixed threshold
  // keeps every block over 1 MiB its own mapping, returned to the system when freed.
  mallopt(M_MMAP_THRESHOLD, 1 << 20);
#endif
  CLI::App root{
      "gantrycal: hand-eye calibration of a 3D structured-light sensor on a gantry robot.\n"
      "The global options may come before or after the command.\n"
      "Examples:\n"
      "  gantrycal calibrate samples/demo\n"
      "  gantrycal validate samples/demo\n"
      "  gantrycal inspect samples/demo --out /tmp/inspect\n"
      "  gantrycal regress samples/regression -q\n"
      "  gantrycal simulate /tmp/sim --seed 7 --pattern circles\n",
      "gantrycal"};
  root.require_subcommand(1);
  // Inherited by every command added below: an option the command does not know is tried on the
  // root, so the global flags work after the command too (`gantrycal calibrate D -v`).
  root.fallthrough();
  root.set_version_flag("--version", "gantrycal 0.1.0");
  root.footer("Pipeline parameters (--set stage.param=value, --pipeline FILE): `gantrycal calibrate --help` lists\n"
              "every one with its default and allowed values.");
  bool quiet = false;
  bool verbose = false;
  root.add_flag("-q,--quiet", quiet, "Print errors only");
  root.add_flag("-v,--verbose", verbose, "Print what each step does");
  root.add_flag("--json", "Print report.json to standard output instead of the summary (calibrate)");

  const std::vector<Command> commands{addCalibrateCommand(root), addValidateCommand(root), addInspectCommand(root),
                                      addBatchCommand(root),     addRegressCommand(root),   addSimulateCommand(root),
                                      addExportCommand(root),    addLocateCommand(root)};

  try {
    root.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const std::string unknown = unknownCommand(root);
    if (!unknown.empty() && e.get_exit_code() != static_cast<int>(CLI::ExitCodes::Success)) {
      std::cerr << "error: unknown command '" << unknown << "'; the commands are: " << commandNames(commands)
                << "\n";
      return kExitBadInput;
    }
    const int code = root.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
  }
  spdlog::set_pattern("%v");
  // gantrycal reports PCL's read errors in its own words; PCL's console lines would only repeat them.
  pcl::console::setVerbosityLevel(verbose ? pcl::console::L_WARN : pcl::console::L_ALWAYS);
  spdlog::set_level(quiet ? spdlog::level::err : verbose ? spdlog::level::debug : spdlog::level::info);

  try {
    for (const auto& command : commands) {
      if (!command.app->parsed()) continue;
      if (!forwardFlag(root, "--json", command)) {
        std::string owners;
        for (const auto& c : commands) {
          if (c.app->get_option_no_throw("--json") != nullptr) owners += (owners.empty() ? "" : ", ") + c.app->get_name();
        }
        std::cerr << "error: --json is an option of " << owners << ", not of " << command.app->get_name() << "\n";
        return kExitBadInput;
      }
      return command.run();
    }
  } catch (const std::logic_error& e) {
    // A broken invariant of gantrycal's own code, never the user's bad input.
    std::cerr << "internal error (a bug in gantrycal, please report it): " << e.what() << "\n";
    return gantrycal::pipeline::kExitInternal;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
  return kExitBadInput;
}
