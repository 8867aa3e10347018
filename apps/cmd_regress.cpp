// gantrycal regress DIR: every dataset below DIR with an expected.yaml, compared.
#include "commands.h"

#include <gantrycal/pipeline/file_io.h>
#include <gantrycal/pipeline/junit.h>
#include <gantrycal/pipeline/regression.h>
#include <gantrycal/pipeline/report.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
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
      "  gantrycal regress samples/demo\n"
      "  gantrycal regress /data/cells --update\n"
      "  gantrycal regress /data/cells --shard 2/4 --jsonl regress-2.jsonl   # a quarter of them\n"
      "  gantrycal regress /data/cells --junit regress.xml                   # for a CI system's test report\n"
      "With --shard K/N only a share runs: the datasets' paths relative to DIR are sorted and every\n"
      "N-th from the K-th on is taken; the N shards' JSON lines together are the whole run's\n"
      "(docs/large-runs.md). A shard that gets no dataset exits 0.");
  auto dir = std::make_shared<std::string>();
  auto update = std::make_shared<bool>(false);
  cmd->add_option("DIR", *dir, "Folder searched for datasets with an expected.yaml")->required();
  auto shard_text = std::make_shared<std::string>();
  auto jsonl = std::make_shared<std::string>();
  cmd->add_flag("--update", *update, "Rewrite every expected.yaml from this run");
  cmd->add_option("--shard", *shard_text,
                  "Run only shard K of N of the datasets (K from 1): for CI matrices, Slurm arrays, GNU parallel")
      ->check(pipeline::checkShardText);
  cmd->add_option("--jsonl", *jsonl, "Write one JSON line per dataset (its comparisons) to this file");
  auto junit = std::make_shared<std::string>();
  cmd->add_option("--junit", *junit,
                  "Write a JUnit XML report to this file: one test case per dataset, named by its path below DIR; "
                  "a failure's message lists the quantities beyond their limits");
  auto run = [dir, update, shard_text, jsonl, junit]() -> int {
    std::error_code ec;
    if (!fs::is_directory(*dir, ec)) {
      std::cerr << "error: " << *dir << ": not a folder\n";
      return kExitBadInput;
    }
    const auto found = pipeline::findRegressionDatasets(*dir);
    if (found.empty()) {
      std::cerr << "error: " << *dir << ": no dataset with both dataset.yaml and expected.yaml below it\n";
      return kExitBadInput;
    }
    // Named relative to DIR (the shard key too), so the same tree sharded from any folder splits
    // the same way.
    auto nameOf = [&](const fs::path& d) {
      const std::string name = fs::relative(d, *dir, ec).generic_string();
      return name.empty() || name == "." ? d.generic_string() : name;
    };
    std::vector<fs::path> datasets = found;
    if (!shard_text->empty()) {
      const auto shard = pipeline::parseShard(*shard_text);  // checked when parsed
      std::vector<std::string> keys;
      for (const auto& d : found) keys.push_back(pipeline::shardKey(fs::relative(d, *dir, ec)));
      datasets.clear();
      for (const std::size_t i : pipeline::shardSelection(keys, *shard)) datasets.push_back(found[i]);
      spdlog::info("shard {}/{}: {} of {} datasets", shard->index, shard->count, datasets.size(), found.size());
    }
    std::string lines;
    int failed = 0;
    std::vector<pipeline::JunitCase> cases;
    double wall = 0.0;
    for (const auto& d : datasets) {
      const auto r = pipeline::runRegression(d, *update);
      const std::string name = nameOf(d);
      wall += r.seconds;
      pipeline::JunitCase test_case{name, r.seconds, std::nullopt, {}, std::nullopt};
      if (!r.ok) {
        // The quantities beyond their limits, each with what was expected and what came out.
        std::string off, table;
        int n = 0;
        for (const auto& row : r.rows) {
          if (row.ok) continue;
          off += fmt::format("{}{}: expected {}, got {} (limit {})", n++ ? "; " : "", row.quantity, row.expected,
                             row.actual, row.limit);
          table += fmt::format("{}: expected {}, got {}, limit {}\n", row.quantity, row.expected, row.actual, row.limit);
        }
        // The quantities that failed first; the run's error (which may be the refusal expected) after.
        test_case.failure_message =
            n > 0 ? fmt::format("{} of {} quantities beyond their limits: {}{}", n, r.rows.size(), off,
                                r.error.empty() ? "" : " (the run: " + r.error + ")")
                  : "the run failed: " + r.error;
        test_case.failure_text = table.empty() ? r.error : table;
      }
      cases.push_back(std::move(test_case));
      nlohmann::json j = {{"dataset", name}, {"ok", r.ok}, {"updated", r.updated}, {"seconds", r.seconds}};
      if (!r.error.empty()) j["error"] = r.error;
      j["rows"] = nlohmann::json::array();
      for (const auto& row : r.rows) {
        j["rows"].push_back({{"quantity", row.quantity}, {"expected", row.expected}, {"actual", row.actual},
                             {"limit", row.limit}, {"ok", row.ok}});
      }
      lines += pipeline::jsonText(j, -1) + "\n";
      spdlog::info("{:<4} {} ({:.1f} s){}", r.ok ? "ok" : "FAIL", name, r.seconds,
                   r.updated ? " [expected.yaml updated]" : "");
      failed += r.ok ? 0 : 1;
      spdlog::info("     {:<32} {:>14} {:>14} {:>16}", "quantity", "expected", "actual", "limit");
      for (const auto& row : r.rows) {
        spdlog::info("  {}  {:<32} {:>14} {:>14} {:>16}", row.ok ? " " : "!", row.quantity, row.expected,
                     // A failed row's value in full: it may be what says why (a state, a refusal).
                     row.ok && row.actual.size() > 14 ? row.actual.substr(0, 11) + "..." : row.actual, row.limit);
      }
      if (!r.ok && !r.error.empty()) spdlog::info("     run error: {}", r.error);
    }
    spdlog::info("{} passed, {} failed", datasets.size() - static_cast<std::size_t>(failed), failed);
    try {
      if (!jsonl->empty()) pipeline::writeFileAtomically(*jsonl, lines);
      if (!junit->empty()) pipeline::writeFileAtomically(*junit, pipeline::junitXml("gantrycal regress", "gantrycal.regress", cases, wall));
    } catch (const std::exception& e) {
      std::cerr << "error: " << e.what() << "\n";
      return kExitBadInput;
    }
    return failed ? kExitNotPossible : kExitOk;
  };
  return {cmd, run};
}

}  // namespace gantrycal::app
