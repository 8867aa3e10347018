// No docs drift (issue 27): every command of the CLI has its row in the README's command table and
// its section in docs/outputs.md, every option its --help lists is documented there (simulate's in
// docs/simulator.md), and no option the README's table or a section heading names is missing from
// the CLI. The next option cannot be added without its docs.
#include "cli_runner.h"
#include "test_support.h"

#include <gantrycal/pipeline/config.h>
#include <gantrycal/pipeline/file_io.h>

#include <catch2/catch.hpp>

#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

using namespace gantrycal;
using test::runCli;

namespace {

/// The commands `gantrycal --help` lists under "Subcommands:".
std::vector<std::string> cliCommands() {
  const auto r = runCli("--help");
  REQUIRE(r.code == 0);
  std::vector<std::string> out;
  std::istringstream in(r.output.substr(r.output.find("Subcommands:")));
  std::string line;
  const std::regex entry("^  ([a-z]+) {2,}\\S.*");
  std::smatch m;
  while (std::getline(in, line)) {
    if (std::regex_match(line, m, entry)) out.push_back(m[1]);
  }
  return out;
}

/// Every long option (--name) in `text`, without the leading dashes; "--" followed by a letter,
/// not inside a word.
std::set<std::string> longOptions(const std::string& text) {
  std::set<std::string> out;
  const std::regex option("(^|[^a-z0-9-])--([a-z][a-z0-9-]*)");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), option); it != std::sregex_iterator(); ++it) {
    out.insert((*it)[2]);
  }
  return out;
}

/// The options `gantrycal COMMAND --help` lists in its "Options:" part (one per line, first).
std::set<std::string> cliOptions(const std::string& command) {
  const auto r = runCli(command + " --help");
  REQUIRE(r.code == 0);
  std::set<std::string> out;
  std::istringstream in(r.output);
  std::string line;
  const std::regex entry("^ {2}(?:-[a-zA-Z],)?--([a-z][a-z0-9-]*).*");
  std::smatch m;
  while (std::getline(in, line)) {
    if (std::regex_match(line, m, entry)) out.insert(m[1]);
  }
  out.erase("help");
  return out;
}

/// The README's command table: command -> (its syntax cell, the whole row).
std::map<std::string, std::pair<std::string, std::string>> readmeRows() {
  std::map<std::string, std::pair<std::string, std::string>> rows;
  std::istringstream in(pipeline::readFile(test::sourceDir() / "README.md"));
  std::string line;
  const std::regex row("^\\| `gantrycal ([a-z]+)([^`]*)` \\|.*");
  std::smatch m;
  while (std::getline(in, line)) {
    if (std::regex_match(line, m, row)) rows[m[1]] = {std::string(m[1]) + std::string(m[2]), line};
  }
  return rows;
}

/// docs/outputs.md's sections "## `gantrycal COMMAND ...`": command -> (heading, section text).
std::map<std::string, std::pair<std::string, std::string>> outputsSections() {
  std::map<std::string, std::pair<std::string, std::string>> sections;
  const std::string text = pipeline::readFile(test::sourceDir() / "docs" / "outputs.md");
  const std::regex heading("\n## `gantrycal ([a-z]+)([^`]*)`");
  std::vector<std::pair<std::size_t, std::smatch>> found;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), heading); it != std::sregex_iterator(); ++it) {
    const std::size_t start = static_cast<std::size_t>(it->position(0));
    const std::size_t end = text.find("\n## ", start + 1);
    sections[(*it)[1]] = {(*it)[1].str() + (*it)[2].str(), text.substr(start, end == std::string::npos ? std::string::npos : end - start)};
  }
  return sections;
}

}  // namespace

TEST_CASE("docs: every command and option of the CLI is in the README and docs/outputs.md, and nothing else", "[docs][cli]") {
  const std::vector<std::string> commands = cliCommands();
  REQUIRE(commands.size() >= 8);
  const auto rows = readmeRows();
  const auto sections = outputsSections();
  const std::string simulator = pipeline::readFile(test::sourceDir() / "docs" / "simulator.md");
  // Options of the root that every command accepts (gantrycal --help).
  const std::set<std::string> global{"quiet", "verbose", "version", "help", "json"};
  for (const std::string& command : commands) {
    INFO("gantrycal " << command);
    const auto row = rows.find(command);
    const auto section = sections.find(command);
    CHECK(row != rows.end());
    CHECK(section != sections.end());
    if (row == rows.end() || section == sections.end()) continue;
    const std::set<std::string> cli = cliOptions(command);
    std::set<std::string> documented = longOptions(row->second.second + section->second.second);
    if (command == "simulate") {
      const auto more = longOptions(simulator);
      documented.insert(more.begin(), more.end());
    }
    for (const std::string& option : cli) {
      INFO("--" << option << " is in `gantrycal " << command << " --help` but neither in the README's row nor in "
                   "its section of docs/outputs.md");
      CHECK(documented.count(option) == 1);
    }
    // What the syntax says exists: the README's first cell and the section's heading.
    for (const std::string& option : longOptions(row->second.first + " " + section->second.first)) {
      INFO("--" << option << " is in the syntax the docs give for `gantrycal " << command << "` but not in its --help");
      CHECK((cli.count(option) == 1 || global.count(option) == 1));
    }
  }
  // And no row or section for a command that does not exist.
  for (const auto& [command, row] : rows) {
    INFO("README row for `gantrycal " << command << "`");
    CHECK(std::find(commands.begin(), commands.end(), command) != commands.end());
  }
  for (const auto& [command, section] : sections) {
    INFO("docs/outputs.md section for `gantrycal " << command << "`");
    CHECK(std::find(commands.begin(), commands.end(), command) != commands.end());
  }
}

TEST_CASE("cli: a usage error is said as every error is, with where the options are listed", "[docs][cli]") {
  const auto missing = runCli("calibrate");
  CHECK(missing.code == 2);
  CHECK_THAT(missing.output, Catch::Matchers::StartsWith("error: ") &&
                                 Catch::Matchers::Contains("DATASET is required") &&
                                 Catch::Matchers::Contains("`gantrycal calibrate --help` lists the options"));
  const auto unknown = runCli("export x.yaml --bogus");
  CHECK(unknown.code == 2);
  CHECK_THAT(unknown.output, Catch::Matchers::Contains("error: ") && Catch::Matchers::Contains("--bogus") &&
                                 !Catch::Matchers::Contains("Run with --help"));
  const auto version = runCli("--version");
  CHECK(version.code == 0);
  // The project's own version (CMakeLists.txt), as the installed package's version file says it.
  const std::string cmake = pipeline::readFile(test::sourceDir() / "CMakeLists.txt");
  std::smatch m;
  REQUIRE(std::regex_search(cmake, m, std::regex("project\\(gantrycal VERSION ([0-9]+\\.[0-9]+\\.[0-9]+)")));
  CHECK(version.output == "gantrycal " + m[1].str() + "\n");
  // The changelog has that version's section.
  CHECK_THAT(pipeline::readFile(test::sourceDir() / "CHANGELOG.md"), Catch::Matchers::Contains("\n## " + m[1].str() + " ("));
}

TEST_CASE("messages: every stage parameter a message names exists, with a value it takes", "[docs][cli]") {
  // Issue 26: messages use the user's words, and every option a message mentions exists. The
  // words a user types for a stage parameter are STAGE.PARAM (`--set`, a pipeline file); each one
  // in a string literal of the sources must be a parameter of the registry, and a value written
  // after it ("solve.sensor_scale=fixed") one that parameter accepts.
  namespace fs = std::filesystem;
  const std::regex literal("\"((?:[^\"\\\\]|\\\\.)*)\"");
  std::string stages;
  for (const auto& stage : pipeline::stageRegistry()) stages += (stages.empty() ? "" : "|") + stage.name;
  const std::regex key("\\b(" + stages + ")\\.([a-z0-9_]+)\\b(=([a-z0-9_.]*[a-z0-9_]))?");
  int named = 0;
  for (const char* dir : {"calib", "filters", "pipeline", "apps"}) {
    for (const auto& e : fs::recursive_directory_iterator(test::sourceDir() / dir)) {
      const std::string ext = e.path().extension().string();
      if (!e.is_regular_file() || (ext != ".cpp" && ext != ".hpp" && ext != ".h")) continue;
      std::istringstream in(pipeline::readFile(e.path()));
      std::string line;
      int number = 0;
      while (std::getline(in, line)) {
        ++number;
        const auto first = line.find_first_not_of(' ');
        if (first != std::string::npos && line.compare(first, 2, "//") == 0) continue;
        for (std::sregex_iterator l(line.begin(), line.end(), literal), end; l != end; ++l) {
          const std::string text = (*l)[1];
          for (std::sregex_iterator k(text.begin(), text.end(), key); k != end; ++k) {
            const std::string stage = (*k)[1], param = (*k)[2];
            if (stage == "report" && (param == "html" || param == "json" || param == "css")) continue;  // files
            INFO(e.path().string() << ":" << number << ": " << (*k)[0]);
            const pipeline::StageSpec* spec = pipeline::findStage(stage);
            REQUIRE(spec);
            const pipeline::ParamSpec* p = spec->param(param);
            CHECK(p);
            if (p && (*k)[4].matched) {
              pipeline::PipelineConfig config;
              const auto refusal = p->set(config, {(*k)[4].str()});
              INFO(refusal.value_or("accepted"));
              CHECK_FALSE(refusal);
            }
            ++named;
          }
        }
      }
    }
  }
  CHECK(named >= 8);  // the scan reads the sources (solve.robot_sigma_mm, solve.sensor_scale=fixed, ...)
}
