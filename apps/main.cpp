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

/// glibc's mmap threshold (mallopt(3), M_MMAP_THRESHOLD) for `command`. Left alone, glibc raises
/// it to the size of the largest block freed (up to 32 MiB), so a capture's large blocks come
/// from the heap from the second capture on, and the heap keeps what was freed: the peak of a
/// calibrate grew with every capture. Every fresh block of its own mapping instead costs a page
/// fault per 4 KiB page touched (~8 us on the VM of docs/benchmarks.md; the huge buffers of a
/// capture are advised huge pages by the loaders). So: a dataset's commands keep blocks of 2 MiB
/// and more their own mappings (the cloud, the decoded data, the image; segmentation's and
/// extraction's smaller working arrays are reused from the heap): peak flat in the captures.
/// batch and regress, which run dataset after dataset in one process, keep blocks up to 32 MiB
/// (a 1280x1024 capture's) on the heap for the next dataset to reuse: faster by a quarter, and
/// a peak flat in the number of datasets (docs/benchmarks.md, "Peak memory").
void tuneAllocator(const Command& command) {
#if defined(__GLIBC__)
  const std::string& name = command.app->get_name();
  mallopt(M_MMAP_THRESHOLD, name == "batch" || name == "regress" ? 32 << 20 : 2 << 20);
#else
  (void)command;
#endif
}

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
  CLI::App root{
      "gantrycal: hand-eye calibration of a 3D structured-light sensor on a gantry robot.\n"
      "The global options may come before or after the command.\n"
      "Examples:\n"
      "  gantrycal calibrate samples/demo\n"
      "  gantrycal validate samples/demo\n"
      "  gantrycal inspect samples/demo --out /tmp/inspect\n"
      "  gantrycal regress samples/demo -q\n"
      "  gantrycal simulate /tmp/sim --seed 7 --pattern circles\n",
      "gantrycal"};
  root.require_subcommand(1);
  // Inherited by every command added below: an option the command does not know is tried on the
  // root, so the global flags work after the command too (`gantrycal calibrate D -v`).
  root.fallthrough();
  root.set_version_flag("--version", std::string("gantrycal ") + GANTRYCAL_VERSION);
  root.footer("Pipeline parameters (--set stage.param=value, --pipeline FILE): `gantrycal calibrate --help` lists\n"
              "every one with its default and allowed values.");
  bool quiet = false;
  bool verbose = false;
  root.add_flag("-q,--quiet", quiet, "Print errors only");
  root.add_flag("-v,--verbose", verbose, "Print what each step does");
  root.add_flag("--json", "Print report.json to standard output instead of the summary (calibrate)");

  const std::vector<Command> commands{addCalibrateCommand(root), addValidateCommand(root), addInspectCommand(root),
                                      addBatchCommand(root),     addRegressCommand(root),   addSimulateCommand(root),
                                      addExportCommand(root),    addLocateCommand(root),    addAssistCommand(root)};

  try {
    root.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const std::string unknown = unknownCommand(root);
    if (!unknown.empty() && e.get_exit_code() != static_cast<int>(CLI::ExitCodes::Success)) {
      std::cerr << "error: unknown command '" << unknown << "'; the commands are: " << commandNames(commands)
                << "\n";
      return kExitBadInput;
    }
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return root.exit(e) == 0 ? kExitOk : kExitBadInput;
    // A usage error in gantrycal's own words, as every other error: "error: ...", and where the
    // options are listed.
    std::string command = "gantrycal";
    for (const CLI::App* sub : root.get_subcommands()) command += " " + sub->get_name();
    std::cerr << "error: " << e.what() << "; `" << command << " --help` lists the options\n";
    return kExitBadInput;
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
      tuneAllocator(command);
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
