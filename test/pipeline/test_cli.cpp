// The gantrycal command line as a user runs it: exit codes, messages, and what it writes.
#include "cli_runner.h"
#include "test_support.h"

#include <gantrycal/pipeline/file_io.h>
#include <gantrycal/pipeline/regression.h>
#include <gantrycal/pipeline/simulator.h>

#include <nlohmann/json.hpp>

#include <sstream>

namespace fs = std::filesystem;
using namespace gantrycal;
using namespace gantrycal::pipeline;
using Catch::Matchers::Contains;
using test::runCli;

namespace {

fs::path simulated(const std::string& name, std::uint64_t seed, bool disagreeing_contacts = false) {
  const auto dir = test::scratchDir(name);
  SimulatorOptions o = simulatorPreset("demo");
  o.seed = seed;
  if (disagreeing_contacts) {
    o.contact_offsets = {{{}, 1, {0.5, 0.5, 0}}, {{}, 2, {0.5, 0, -1}}, {{}, 3, {0, -1, 0}}, {{}, 4, {1, 0, 0}}};
  }
  simulateDataset(o, dir);
  return dir;
}

}  // namespace

TEST_CASE("cli: --help lists the commands, usage errors exit 2", "[cli]") {
  const auto help = runCli("--help");
  CHECK(help.code == 0);
  for (const char* c : {"calibrate", "validate", "inspect", "batch", "regress", "simulate"}) CHECK_THAT(help.output, Contains(c));
  CHECK(runCli("calibrate").code == 2);
  CHECK(runCli("frobnicate").code == 2);
}

TEST_CASE("cli: an unknown command is named with the list of commands (2)", "[cli]") {
  for (const char* args : {"frobnicate", "-q frobnicate", "frobnicate samples/demo"}) {
    const auto r = runCli(args);
    INFO(args << "\n" << r.output);
    CHECK(r.code == 2);
    CHECK_THAT(r.output, Contains("error: unknown command 'frobnicate'; the commands are: calibrate, validate, "
                                  "inspect, batch, regress, simulate"));
  }
  const auto none = runCli("");
  CHECK(none.code == 2);
  CHECK_THAT(none.output, !Contains("unknown command"));
}

TEST_CASE("cli: the global flags -q, -v and --json work before and after the command", "[cli]") {
  const auto dir = simulated("cli_global_flags", 29);
  const auto normal = runCli("validate " + dir.string());
  REQUIRE(normal.code == 0);
  REQUIRE_THAT(normal.output, Contains("ok: the dataset is valid"));
  for (const std::string& args : {"-q validate " + dir.string(), "validate " + dir.string() + " -q",
                                  "validate --quiet " + dir.string()}) {
    const auto r = runCli(args);
    INFO(args << "\n" << r.output);
    CHECK(r.code == 0);
    CHECK(r.output.empty());  // errors only, and there are none
  }
  for (const std::string& args : {"-v validate " + dir.string(), "validate " + dir.string() + " -v",
                                  "validate " + dir.string() + " --verbose"}) {
    const auto r = runCli(args);
    INFO(args << "\n" << r.output);
    CHECK(r.code == 0);
    CHECK_THAT(r.output, Contains("ok: the dataset is valid"));
  }

  const auto out = test::scratchDir("cli_global_flags_out");
  for (const std::string& args : {"--json calibrate " + dir.string() + " --out " + (out / "before").string(),
                                  "calibrate " + dir.string() + " --out " + (out / "after").string() + " --json",
                                  "calibrate --json " + dir.string() + " -q --out " + (out / "mixed").string()}) {
    const auto r = runCli(args);
    INFO(args << "\n" << r.output);
    CHECK(r.code == 0);
    nlohmann::json j;
    REQUIRE_NOTHROW(j = nlohmann::json::parse(r.output));  // stdout carries the JSON only
    CHECK(j["ok"] == true);
  }
  const auto wrong = runCli("--json validate " + dir.string());
  CHECK(wrong.code == 2);
  CHECK_THAT(wrong.output, Contains("error: --json is an option of calibrate, not of validate"));
  const auto wrong_after = runCli("validate " + dir.string() + " --json");
  CHECK(wrong_after.code == 2);
  CHECK_THAT(wrong_after.output, Contains("--json"));
}

TEST_CASE("cli: validate a good dataset (0) and a missing one (2)", "[cli]") {
  const auto dir = simulated("cli_validate", 21);
  const auto ok = runCli("validate " + dir.string());
  CHECK(ok.code == 0);
  CHECK_THAT(ok.output, Contains("origin") && Contains("640x512") && Contains("ok: the dataset is valid"));
  const auto missing = runCli("validate " + (dir / "nope").string());
  CHECK(missing.code == 2);
  CHECK_THAT(missing.output, Contains("error: ") && Contains("nope"));
}

TEST_CASE("cli: calibrate writes the outputs, a failing run keeps the earlier calibration.yaml byte for byte",
          "[cli]") {
  const auto good = simulated("cli_good", 22);
  const auto out = test::scratchDir("cli_out");
  const auto run = runCli("calibrate " + good.string() + " --out " + out.string());
  INFO(run.output);
  REQUIRE(run.code == 0);
  CHECK_THAT(run.output, Contains("tool_T_sensor") && Contains("checks: mean"));
  for (const char* f : {"calibration.yaml", "report.json", "report.html"}) CHECK(fs::exists(out / f));
  const std::string before = readFile(out / "calibration.yaml");
  CHECK(nlohmann::json::parse(readFile(out / "report.json"))["ok"] == true);

  const auto bad = simulated("cli_bad", 23, true);
  const auto fail = runCli("calibrate " + bad.string() + " --out " + out.string());
  INFO(fail.output);
  CHECK(fail.code == 1);
  CHECK_THAT(fail.output, Contains("error: ") && Contains("contact"));
  CHECK(readFile(out / "calibration.yaml") == before);
  CHECK(nlohmann::json::parse(readFile(out / "report.json"))["ok"] == false);

  const auto best = runCli("calibrate " + bad.string() + " --out " + (out / "best").string() + " --best-effort");
  CHECK(best.code == 0);
  CHECK_THAT(best.output, Contains("BEST EFFORT"));
  CHECK_THAT(readFile(out / "best" / "calibration.yaml"), Contains("best_effort: true"));
}

TEST_CASE("cli: an unwritable --out and a bad --set are clear errors (2)", "[cli]") {
  const auto good = simulated("cli_unwritable", 24);
  writeFileAtomically(good / "blocker", "x");
  const auto r = runCli("calibrate " + good.string() + " --out " + (good / "blocker" / "out").string());
  CHECK(r.code == 2);
  CHECK_THAT(r.output, Contains("error: cannot create the output folder"));
  const auto s = runCli("calibrate " + good.string() + " --set interpolate.method=magic");
  CHECK(s.code == 2);
  CHECK_THAT(s.output, Contains("error: ") && Contains("ray_plane, area_ratio"));
}

TEST_CASE("cli: regress passes on a stored expectation and fails with a table when it moves", "[cli]") {
  const auto root = test::scratchDir("cli_regress");
  const auto dir = root / "cell";
  fs::create_directories(dir);
  fs::copy(simulated("cli_regress_src", 25), dir, fs::copy_options::recursive);
  writeFileAtomically(dir / "expected.yaml", "format: gantrycal-expected/1\nexit_code: 0\ntruth:\n  rotation_deg: 0.05\n  translation_mm: 0.3\n");
  const auto update = runCli("regress " + root.string() + " --update");
  INFO(update.output);
  CHECK(update.code == 0);
  CHECK_THAT(readFile(dir / "expected.yaml"), Contains("translation:"));
  const auto again = runCli("regress " + root.string());
  CHECK(again.code == 0);
  CHECK_THAT(again.output, Contains("1 passed, 0 failed"));

  Expectation e = loadExpectation(dir / "expected.yaml");
  REQUIRE(e.translation_mm);
  e.translation_mm->x() += 1.0;  // as if the calibration had moved by 1 mm
  saveExpectation(e, dir / "expected.yaml");
  const auto moved = runCli("regress " + root.string());
  CHECK(moved.code == 1);
  CHECK_THAT(moved.output, Contains("FAIL") && Contains("translation vs expected"));
  CHECK(runCli("regress " + (root / "empty_nothing").string()).code == 2);

  // --junit for a CI system (issue 27): the case named by its path below DIR, its failure's
  // message naming the quantity that moved; a second dataset of the same folder name under
  // another parent is a test case of its own.
  fs::create_directories(root / "other");
  fs::copy(dir, root / "other" / "cell", fs::copy_options::recursive);
  const fs::path xml = root.parent_path() / "cli_regress_junit.xml";
  const auto junit = runCli("regress " + root.string() + " --junit " + xml.string());
  CHECK(junit.code == 1);
  const std::string report = readFile(xml);
  CHECK_THAT(report, Contains("<testsuite name=\"gantrycal regress\" tests=\"2\" failures=\"2\""));
  CHECK_THAT(report, Contains("name=\"cell\"") && Contains("name=\"other/cell\""));
  CHECK_THAT(report, Contains("<failure message=\"1 of ") && Contains("quantities beyond their limits: translation vs expected"));
}

TEST_CASE("cli: batch keeps going past a failing dataset and writes JSON lines and JUnit XML", "[cli]") {
  const auto good = simulated("cli_batch_good", 26);
  const auto bad = simulated("cli_batch_bad", 27, true);
  const auto out = test::scratchDir("cli_batch_out");
  const auto r = runCli("batch " + good.string() + " " + bad.string() + " --out-root " + out.string() +
                           " --jsonl " + (out / "runs.jsonl").string() + " --junit " + (out / "junit.xml").string());
  INFO(r.output);
  CHECK(r.code == 1);
  CHECK_THAT(r.output, Contains("1 passed, 1 failed"));
  const std::string lines = readFile(out / "runs.jsonl");
  const auto first = nlohmann::json::parse(lines.substr(0, lines.find('\n')));
  CHECK(first["ok"] == true);
  CHECK_THAT(readFile(out / "junit.xml"), Contains("<testsuite") && Contains("failures=\"1\"") && Contains("<failure"));
}

TEST_CASE("cli: inspect writes an annotated image per capture and the captures array", "[cli]") {
  const auto dir = simulated("cli_inspect", 28);
  const auto out = test::scratchDir("cli_inspect_out");
  const auto r = runCli("inspect " + dir.string() + " --out " + out.string());
  INFO(r.output);
  CHECK(r.code == 0);
  CHECK(fs::exists(out / "00_origin.png"));
  const auto j = nlohmann::json::parse(readFile(out / "report.json"));
  REQUIRE(j["captures"].size() == 3);
  CHECK(j["captures"][0]["markers"].size() == 63);
}

TEST_CASE("cli: inspect of a lone capture checks its board options as dataset.yaml's board (2)", "[cli]") {
  const auto dir = simulated("cli_inspect_single", 30);
  const Dataset ds = loadDataset(dir);
  REQUIRE(ds.board.pattern == Pattern::chessboard);
  const std::string pcd = ds.captures.front().cloud.string();
  std::ostringstream spacing;
  spacing << " --spacing " << ds.board.spacing_mm;
  const std::string grid = " --rows " + std::to_string(ds.board.rows) + " --cols " + std::to_string(ds.board.cols);
  const auto out = test::scratchDir("cli_inspect_single_out");

  const auto ok = runCli("inspect " + pcd + grid + spacing.str() + " --cloud-units mm --out " + (out / "ok").string());
  INFO(ok.output);
  CHECK(ok.code == 0);
  const auto j = nlohmann::json::parse(readFile(out / "ok" / "report.json"));
  REQUIRE(j["captures"].size() == 1);
  CHECK(j["captures"][0]["markers"].size() == 63);

  struct Bad {
    std::string args;
    std::vector<std::string> words;
  };
  const std::vector<Bad> bad = {
      {grid + spacing.str() + " --cloud-units milimetres", {"error: --cloud-units", "use mm, m or auto", "'milimetres'"}},
      {grid, {"error: --spacing", "in mm", "not given"}},
      {grid + " --spacing -5", {"error: --spacing", "got -5"}},
      {spacing.str(), {"error: --rows and --cols", "got 0 x 0"}},
      {grid + spacing.str() + " --pattern charuco", {"error: --pattern 'charuco'", "dataset.yaml"}},
      {grid + spacing.str() + " --pattern squares", {"error: --pattern 'squares'", "chessboard, circles or asymmetric_circles"}},
      {" --pattern asymmetric_circles --rows 2 --cols 5" + spacing.str(), {"error: --pattern, --rows, --cols, --spacing", "rows >= 3"}},
  };
  for (const auto& b : bad) {
    const auto r = runCli("inspect " + pcd + b.args + " --out " + (out / "bad").string());
    INFO(b.args << "\n" << r.output);
    CHECK(r.code == 2);
    for (const auto& w : b.words) CHECK_THAT(r.output, Contains(w));
    CHECK_FALSE(fs::exists(out / "bad"));  // refused before anything ran
  }
}
