// gantrycal simulate OUT: renders a dataset with its ground truth (docs/simulator.md).
#include "commands.h"

#include <gantrycal/pipeline/simulator.h>

#include <spdlog/spdlog.h>

#include <iostream>
#include <memory>
#include <string>
#include <vector>

namespace gantrycal::app {
namespace {

using pipeline::SimulatorOptions;

/// The options of the parameter table, each bound to a text holder: after parsing, every one
/// given is applied over the preset, in table order (the board before the markers read
/// according to it).
class SimulatorCli {
 public:
  /// Adds every parameter of pipeline::simulatorParameters() to `app`, group by group.
  explicit SimulatorCli(CLI::App* app) {
    const auto& table = pipeline::simulatorParameters();
    values_.resize(table.size());
    options_.resize(table.size(), nullptr);
    for (const auto& group : pipeline::simulatorParameterGroups()) {
      for (std::size_t i = 0; i < table.size(); ++i) {
        const auto& p = table[i];
        if (p.group != group) continue;
        CLI::Option* opt = app->add_option(p.name, values_[i], p.help)->group(p.group)->type_name(p.type_name);
        if (p.repeatable) {
          opt->expected(1)->take_all();
        } else {
          opt->expected(1);
        }
        if (!p.default_value.empty()) opt->default_str(p.default_value);
        options_[i] = opt;
      }
    }
  }

  /// Every option given, over `o`; throws std::invalid_argument for a value that does not parse
  /// (the table's message names the flag and the value).
  void apply(SimulatorOptions& o) const {
    const auto& table = pipeline::simulatorParameters();
    for (std::size_t i = 0; i < table.size(); ++i) {
      if (options_[i] == nullptr || options_[i]->count() == 0) continue;
      if (const pipeline::Refusal why = table[i].set(o, values_[i])) throw std::invalid_argument(*why);
    }
  }

 private:
  // std::vector<std::string> for every option: CLI11 keeps the last value of a single option
  // in it and all values of a repeatable one.
  std::vector<std::vector<std::string>> values_;
  std::vector<CLI::Option*> options_;
};

std::string quoteIfNeeded(const std::string& s) {
  if (!s.empty() && s.find_first_of(" \t'\"\\$`!*?;&|<>()[]{}#~") == std::string::npos) return s;
  std::string q = "'";
  for (const char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// The command line as parsed: "gantrycal simulate OUT --name value ..." (options in declaration order).
std::string commandLine(const CLI::App* cmd) {
  std::string line = "gantrycal simulate";
  for (const CLI::Option* opt : cmd->get_options()) {
    if (opt->count() == 0 || opt->nonpositional()) continue;
    for (const auto& r : opt->results()) line += " " + quoteIfNeeded(r);
  }
  for (const CLI::Option* opt : cmd->get_options()) {
    // --force changes nothing in the files, so it is left out: regenerating gives the same bytes.
    if (opt->count() == 0 || !opt->nonpositional() || opt->get_name() == "--help" || opt->get_name() == "--force") {
      continue;
    }
    const std::string name = opt->get_name();
    if (opt->get_expected_min() == 0) {
      line += " " + name;
      continue;
    }
    for (const auto& r : opt->results()) line += " " + name + " " + quoteIfNeeded(r);
  }
  return line;
}

}  // namespace

Command addSimulateCommand(CLI::App& root) {
  auto* cmd = root.add_subcommand(
      "simulate",
      "Render a dataset of a structured-light sensor on a gantry head, with its ground truth.\n"
      "Writes OUT/dataset.yaml, OUT/captures/NN_<id>.pcd (+ .png), OUT/truth.yaml. Deterministic for a\n"
      "seed. A preset sets every option first (defaults shown below are preset 'good'); any option\n"
      "given overrides it. Exit code 0 when written, 2 on bad options or an unwritable OUT, 3 internal error.\n"
      "Presets: good (a realistic good cell, clutter on the table), paper (noise like the paper's\n"
      "cell, a clear table), demo (paper at 640 x 512, as samples/demo), ideal (no noise, no blur,\n"
      "no clutter).\n"
      "Examples:\n"
      "  gantrycal simulate /tmp/sim\n"
      "  gantrycal simulate /tmp/sim --preset paper --seed 7 --pattern circles --print light_on_dark\n"
      "  gantrycal simulate /tmp/sim --move 60,0,0 --move 0,60,0 --move 0,0,40 --gantry-scale-ppm 200,0,0\n"
      "  gantrycal simulate /tmp/sim --contact-offset '#4:0,1,0' --holes-on-markers 2 --cloud-units m\n"
      "  gantrycal simulate /tmp/sim --pattern charuco --squares-x 8 --squares-y 6 --field image --pcd ascii");
  struct State {
    std::string out;
    std::string preset = "good";
    bool force = false;
  };
  auto state = std::make_shared<State>();
  cmd->add_option("OUT", state->out, "Folder to write (new or empty; see --force)")->required();
  std::string preset_names;
  for (const auto& n : pipeline::simulatorPresetNames()) preset_names += (preset_names.empty() ? "" : "|") + n;
  cmd->add_option("--preset", state->preset, "Start from this preset: " + preset_names)
      ->capture_default_str()
      ->check(CLI::IsMember(pipeline::simulatorPresetNames()));
  cmd->add_flag("--force", state->force, "Write into a non-empty OUT, replacing the dataset files in it");
  auto cli = std::make_shared<SimulatorCli>(cmd);

  auto run = [cmd, state, cli]() -> int {
    SimulatorOptions options;
    try {
      options = pipeline::simulatorPreset(state->preset);
      cli->apply(options);
      options.overwrite = state->force;
      options.command_line = commandLine(cmd);
      const auto result = pipeline::simulateDataset(options, state->out);
      for (const auto& w : result.warnings) spdlog::warn("warning: {}", w);
      spdlog::info("wrote {}: {} captures of {} x {}, {} {} markers, {} contacts, {} checks, in {:.2f} s",
                   result.dataset_file.parent_path().string(), result.dataset.captures.size(), options.width_px,
                   options.height_px, result.dataset.board.markerCount(),
                   calib::toString(result.dataset.board.pattern), result.dataset.contacts.size(),
                   result.dataset.checks.size(), result.seconds);
      return kExitOk;
    } catch (const std::invalid_argument& e) {  // the options, said by the checks
      std::cerr << "error: " << e.what() << "\n";
      return kExitBadInput;
    } catch (const std::logic_error& e) {  // any other logic error is a broken invariant
      std::cerr << "internal error (a bug in gantrycal, please report it): " << e.what() << "\n";
      return pipeline::kExitInternal;
    } catch (const std::exception& e) {  // files that cannot be written
      std::cerr << "error: " << e.what() << "\n";
      return kExitBadInput;
    }
  };
  return {cmd, run};
}

}  // namespace gantrycal::app
