#pragma once
// Helpers shared by the gantrycal tests.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <string>
#include <system_error>
#include <vector>

#include <unistd.h>

namespace gantrycal::test {

/// Folder with the real captures (../shared/data/real), set once in CMake.
inline std::filesystem::path realDataDir() { return GANTRYCAL_REAL_DATA; }

/// Folder of the source tree (for samples/).
inline std::filesystem::path sourceDir() { return GANTRYCAL_SOURCE_DIR; }

/// Whether the tests print the figures they measure ("FIGURE ..." lines, quoted in
/// docs/accuracy.md): set GANTRYCAL_PRINT_FIGURES=1.
inline bool printFigures() { return std::getenv("GANTRYCAL_PRINT_FIGURES") != nullptr; }

/// A fresh, empty scratch folder for one test, below the build tree.
inline std::filesystem::path scratchDir(const std::string& name) {
  const auto dir = std::filesystem::path(GANTRYCAL_BINARY_DIR) / "test_scratch" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// A scratch folder for a fixture made once per test process and shared by its test cases
/// (`static` in a helper). ctest runs each test case as a process of its own, several at once,
/// so such a folder carries the process id -- with a fixed name one process would empty it while
/// another reads it -- and it is removed when the process ends. Call it once per name and keep
/// the path (in a function-local static).
inline std::filesystem::path processScratchDir(const std::string& name) {
  struct Removed {
    std::filesystem::path dir;
    ~Removed() {
      std::error_code ignored;
      std::filesystem::remove_all(dir, ignored);
    }
  };
  static std::vector<std::unique_ptr<Removed>> folders;  // destroyed at exit, each folder with it
  folders.push_back(std::make_unique<Removed>(Removed{scratchDir(name + "_" + std::to_string(::getpid()))}));
  return folders.back()->dir;
}

/// The refusal code of a command's output: NAME of its "  code: NAME (docs/refusals.md#NAME)"
/// line (issue 26), empty when there is none.
inline std::string refusalCodeIn(const std::string& output) {
  const std::string tag = "  code: ";
  for (std::size_t at = output.find(tag); at != std::string::npos; at = output.find(tag, at + 1)) {
    if (at != 0 && output[at - 1] != '\n') continue;
    const std::size_t begin = at + tag.size();
    const std::size_t end = output.find(' ', begin);
    if (end == std::string::npos) continue;
    const std::string code = output.substr(begin, end - begin);
    if (output.compare(end, 20 + code.size(), " (docs/refusals.md#" + code + ")") == 0) return code;
  }
  return {};
}

/// The codes docs/refusals.md lists: its "### NAME" headings.
inline std::set<std::string> refusalsDocumented() {
  std::ifstream in(sourceDir() / "docs" / "refusals.md");
  std::set<std::string> codes;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("### ", 0) == 0) codes.insert(line.substr(4));
  }
  return codes;
}

}  // namespace gantrycal::test

/// Skips the rest of a test case when a real-data file is missing, loudly: the line is printed
/// and ctest reports the test as skipped (SKIP_REGULAR_EXPRESSION in test/CMakeLists.txt).
#define GANTRYCAL_REQUIRE_REAL_DATA(relative_path)                                          \
  do {                                                                                      \
    const auto gantrycal_real_path_ = ::gantrycal::test::realDataDir() / (relative_path);   \
    if (!std::filesystem::exists(gantrycal_real_path_)) {                                   \
      WARN("GANTRYCAL SKIPPED: real data not found: " << gantrycal_real_path_.string());    \
      return;                                                                               \
    }                                                                                       \
  } while (false)
