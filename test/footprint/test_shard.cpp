// batch --shard K/N and regress --shard K/N (issue 17): a deterministic share of the datasets, so
// many machines run one list between them and their JSON lines together are the whole run's.
#include "cli_runner.h"
#include "test_support.h"

#include <gantrycal/pipeline/file_io.h>
#include <gantrycal/pipeline/regression.h>
#include <gantrycal/pipeline/simulator.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <sstream>

namespace fs = std::filesystem;
using namespace gantrycal;
using namespace gantrycal::pipeline;
using Catch::Matchers::Contains;
using test::runCli;
using test::shellQuote;

namespace {

/// The JSON lines of `file`, each without the fields that differ between two runs of one
/// dataset (its wall time), as a multiset of texts.
std::multiset<std::string> jsonLineSet(const fs::path& file) {
  std::multiset<std::string> out;
  std::istringstream in(readFile(file));
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    auto j = nlohmann::json::parse(line);
    j.erase("seconds");
    out.insert(j.dump());
  }
  return out;
}

std::vector<std::string> datasetsOf(const std::multiset<std::string>& lines) {
  std::vector<std::string> out;
  for (const auto& l : lines) out.push_back(nlohmann::json::parse(l)["dataset"].get<std::string>());
  return out;
}

std::string joined(const std::vector<std::string>& paths) {
  std::string out;
  for (const auto& p : paths) out += " " + shellQuote(p);
  return out;
}

}  // namespace

TEST_CASE("shard: K/N is parsed, and a value that is not one is refused saying what to write", "[shard]") {
  const auto s = parseShard("3/8");
  REQUIRE(s);
  CHECK(s->index == 3);
  CHECK(s->count == 8);
  CHECK(parseShard("1/1"));
  CHECK(parseShard("8/8"));
  struct Bad {
    const char* text;
    const char* words;
  };
  for (const Bad& b : {Bad{"0/3", "K = 0 outside 1..3"}, Bad{"4/3", "K = 4 outside 1..3"},
                       Bad{"a/b", "not two whole numbers"}, Bad{"3", "not K/N"}, Bad{"1/0", "N outside"},
                       Bad{"-1/3", "K = -1 outside 1..3"}, Bad{"1/3/4", "not two whole numbers"},
                       Bad{" 1/3", "not two whole numbers"}, Bad{"", "not K/N"}}) {
    INFO(b.text);
    std::string error;
    CHECK_FALSE(parseShard(b.text, &error));
    CHECK_THAT(error, Contains(b.words) && Contains("write K/N"));
    CHECK(checkShardText(b.text) == error);
  }
  CHECK(checkShardText("2/5").empty());
}

TEST_CASE("shard: every dataset is in exactly one shard, the shards are balanced and the split ignores the listing order",
          "[shard]") {
  std::vector<std::string> keys;
  for (int i = 0; i < 23; ++i) keys.push_back("cells/cell_" + std::to_string(i * 7 % 23));
  std::mt19937 rng(17);
  for (const int n : {1, 2, 3, 5, 23, 40}) {
    INFO("N = " << n);
    std::map<std::string, int> owner;
    std::size_t smallest = keys.size(), largest = 0;
    for (int k = 1; k <= n; ++k) {
      const auto mine = shardSelection(keys, {k, n});
      CHECK(std::is_sorted(mine.begin(), mine.end()));  // in the order given
      smallest = std::min(smallest, mine.size());
      largest = std::max(largest, mine.size());
      for (const std::size_t i : mine) {
        REQUIRE(i < keys.size());
        CHECK(owner.emplace(keys[i], k).second);  // not in two shards
      }
      // The same datasets listed in another order: the same share.
      std::vector<std::string> shuffled = keys;
      std::shuffle(shuffled.begin(), shuffled.end(), rng);
      std::set<std::string> a, b;
      for (const std::size_t i : mine) a.insert(keys[i]);
      for (const std::size_t i : shardSelection(shuffled, {k, n})) b.insert(shuffled[i]);
      CHECK(a == b);
    }
    CHECK(owner.size() == keys.size());  // none left out
    CHECK(largest - smallest <= 1);
  }
}

TEST_CASE("shard: a dataset named as its folder, with a trailing slash or as its dataset.yaml is one key", "[shard]") {
  CHECK(shardKey("cells/a") == "cells/a");
  CHECK(shardKey("cells/a/") == "cells/a");
  CHECK(shardKey("cells/a/dataset.yaml") == "cells/a");
  CHECK(shardKey("./cells//a") == "cells/a");
  CHECK(shardKey("cells/b") != shardKey("cells/a"));
}

TEST_CASE("shard: batch shards' JSON lines concatenated are the unsharded batch's, whatever the order listed",
          "[shard][cli]") {
  const auto root = test::scratchDir("shard_batch");
  std::vector<std::string> datasets;
  for (int i = 0; i < 2; ++i) {
    SimulatorOptions o = simulatorPreset("demo");
    o.seed = 170 + static_cast<std::uint64_t>(i);
    const fs::path dir = root / ("good_" + std::to_string(i));
    simulateDataset(o, dir);
    datasets.push_back(dir.string());
  }
  fs::create_directories(root / "no_yaml");
  datasets.push_back((root / "no_yaml").string());       // bad input: a row with its error
  datasets.push_back((root / "not_there").string());     // bad input
  datasets.push_back((root / "also_missing").string());  // bad input

  const auto whole = runCli("batch" + joined(datasets) + " --jsonl " + shellQuote((root / "all.jsonl").string()));
  INFO(whole.output);
  CHECK(whole.code == 2);  // the worst row: bad input
  const auto all = jsonLineSet(root / "all.jsonl");
  REQUIRE(all.size() == datasets.size());

  std::vector<std::string> reversed(datasets.rbegin(), datasets.rend());
  for (const int n : {2, 3, 7}) {
    INFO("N = " << n);
    std::multiset<std::string> together;
    for (int k = 1; k <= n; ++k) {
      const fs::path part = root / ("part_" + std::to_string(k) + "_of_" + std::to_string(n) + ".jsonl");
      // Odd shards list the datasets in the other order: a machine's glob need not sort as another's.
      const auto& listed = k % 2 ? reversed : datasets;
      const auto r = runCli("batch" + joined(listed) + " --shard " + std::to_string(k) + "/" + std::to_string(n) +
                            " --jsonl " + shellQuote(part.string()));
      INFO(r.output);
      CHECK((r.code == 0 || r.code == 2));
      CHECK_THAT(r.output, Contains("shard " + std::to_string(k) + "/" + std::to_string(n) + ":"));
      const auto lines = jsonLineSet(part);
      together.insert(lines.begin(), lines.end());
    }
    CHECK(datasetsOf(together) == datasetsOf(all));
    CHECK(together == all);
  }
}

TEST_CASE("shard: regress shards' JSON lines concatenated are the unsharded run's", "[shard][cli]") {
  // Eight small regression datasets of their own (the demo preset at 320 x 256 px), their
  // expected.yaml from one --update run.
  const auto root = test::scratchDir("shard_regress");
  const fs::path samples = root / "datasets";
  for (int i = 0; i < 8; ++i) {
    SimulatorOptions o = simulatorPreset("demo");
    o.seed = 180 + static_cast<std::uint64_t>(i);
    o.width_px = 320;
    o.height_px = 256;
    const fs::path dir = samples / ("cell_" + std::to_string(i));
    simulateDataset(o, dir);
    writeFileAtomically(dir / "expected.yaml", "format: gantrycal-expected/1\nexit_code: 0\n");
  }
  const auto update = runCli("regress " + shellQuote(samples.string()) + " -q --update");
  INFO(update.output);
  REQUIRE(update.code == 0);
  const auto whole = runCli("regress " + shellQuote(samples.string()) + " -q --jsonl " +
                            shellQuote((root / "all.jsonl").string()));
  INFO(whole.output);
  REQUIRE(whole.code == 0);
  const auto all = jsonLineSet(root / "all.jsonl");
  REQUIRE(all.size() == findRegressionDatasets(samples).size());
  REQUIRE(all.size() >= 3);
  const int n = 3;
  std::multiset<std::string> together;
  for (int k = 1; k <= n; ++k) {
    const fs::path part = root / ("part_" + std::to_string(k) + ".jsonl");
    const auto r = runCli("regress " + shellQuote(samples.string()) + " --shard " + std::to_string(k) + "/3 --jsonl " +
                          shellQuote(part.string()));
    INFO(r.output);
    CHECK(r.code == 0);
    const auto lines = jsonLineSet(part);
    CHECK(lines.size() >= all.size() / n);  // balanced: 8 datasets in 3 shards are 3 + 3 + 2
    together.insert(lines.begin(), lines.end());
  }
  CHECK(together == all);

  // More shards than datasets: the empty shards pass (a CI matrix wider than the tree).
  const auto empty = runCli("regress " + shellQuote(samples.string()) + " --shard 50/50 --jsonl " +
                            shellQuote((root / "empty.jsonl").string()));
  CHECK(empty.code == 0);
  CHECK(readFile(root / "empty.jsonl").empty());
}

TEST_CASE("shard: batch and regress refuse a --shard that is not K/N with 1 <= K <= N (2)", "[shard][cli]") {
  for (const char* command : {"batch samples/demo", "regress samples/demo"}) {
    for (const char* bad : {"0/3", "4/3", "a/b", "3"}) {
      const auto r = runCli(std::string(command) + " --shard " + bad);
      INFO(command << " --shard " << bad << "\n" << r.output);
      CHECK(r.code == 2);
      CHECK_THAT(r.output, Contains("--shard") && Contains(std::string("'") + bad + "'") && Contains("write K/N"));
    }
  }
}
