// gantrycal regress DIR: every dataset below DIR with an expected.yaml, compared.
#include "commands.h"

#include <gantrycal/pipeline/regression.h>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <iostream>
#include <memory>

namespace gantrycal::app {
namespace fs = std::filesystem;

Command addRegressCommand(CLI::App& root) {
  auto* cmd = root.add_subcommand(
      "regress",
      "Regression check: calibrate every dataset below DIR that has an expected.yaml and compare the\n"
      "result with it (and with truth.yaml for simulated ones). Nothing is written into the datasets\n"
      "unless --update is given, which rewrites expected.yaml from this run (keeping its tolerances).\n"
      "Exit code 0 when every dataset matches, 1 on any regression, 2 when DIR holds none.\n"
      "Examples:\n"
      "  gantrycal regress samples/regression\n"
      "  gantrycal regress /data/cells --update");
  auto dir = std::make_shared<std::string>();
  auto update = std::make_shared<bool>(false);
  cmd->add_option("DIR", *dir, "Folder searched for datasets with an expected.yaml")->required();
  cmd->add_flag("--update", *update, "Rewrite every expected.yaml from this run");
  auto run = [dir, update]() -> int {
    std::error_code ec;
    if (!fs::is_directory(*dir, ec)) {
      std::cerr << "error: " << *dir << ": not a folder\n";
      return kExitBadInput;
    }
    const auto datasets = pipeline::findRegressionDatasets(*dir);
    if (datasets.empty()) {
      std::cerr << "error: " << *dir << ": no dataset with both dataset.yaml and expected.yaml below it\n";
      return kExitBadInput;
    }
    int failed = 0;
    for (const auto& d : datasets) {
      const auto r = pipeline::runRegression(d, *update);
      const std::string name = fs::relative(d, *dir, ec).string();
      spdlog::info("{:<4} {} ({:.1f} s){}", r.ok ? "ok" : "FAIL", name == "." ? d.string() : name, r.seconds,
                   r.updated ? " [expected.yaml updated]" : "");
      failed += r.ok ? 0 : 1;
      spdlog::info("     {:<32} {:>14} {:>14} {:>16}", "quantity", "expected", "actual", "limit");
      for (const auto& row : r.rows) {
        spdlog::info("  {}  {:<32} {:>14} {:>14} {:>16}", row.ok ? " " : "!", row.quantity, row.expected,
                     row.actual.size() > 14 ? row.actual.substr(0, 11) + "..." : row.actual, row.limit);
      }
      if (!r.ok && !r.error.empty()) spdlog::info("     run error: {}", r.error);
    }
    spdlog::info("{} passed, {} failed", datasets.size() - static_cast<std::size_t>(failed), failed);
    return failed ? kExitNotPossible : kExitOk;
  };
  return {cmd, run};
}

}  // namespace gantrycal::app
