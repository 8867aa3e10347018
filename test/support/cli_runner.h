#pragma once
// Runs the real `gantrycal` binary of the build tree, as a user would, and collects what it says.
// Shared by the command-line tests (test/pipeline/test_cli.cpp, test/pipeline/test_bad_inputs.cpp).
#include "test_support.h"

#include <cstdio>
#include <string>

#include <sys/wait.h>

namespace gantrycal::test {

struct CliResult {
  int code = -1;       ///< exit code; 128 + signal when the process was killed by a signal
  int signal = 0;      ///< the signal that ended it, 0 when it exited
  std::string output;  ///< stdout and stderr, interleaved
};

/// `path` quoted for the shell (single quotes).
inline std::string shellQuote(const std::string& path) {
  std::string out = "'";
  for (const char c : path) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

/// Runs `gantrycal ARGS` (ARGS as the shell would split them) and waits for it. Uses no Catch2
/// macro, so it may run on any thread; code -1 when the process could not be started.
inline CliResult runCliUnchecked(const std::string& args) {
  const std::string cmd = std::string(GANTRYCAL_BINARY_DIR) + "/apps/gantrycal " + args + " 2>&1";
  CliResult r;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (pipe == nullptr) return r;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof(buf), pipe)) r.output.append(buf, n);
  const int status = ::pclose(pipe);
  if (WIFSIGNALED(status)) {
    r.signal = WTERMSIG(status);
    r.code = 128 + r.signal;
  } else {
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  return r;
}

/// runCliUnchecked, failing the test when the process cannot be started.
inline CliResult runCli(const std::string& args) {
  CliResult r = runCliUnchecked(args);
  INFO("gantrycal " << args);
  REQUIRE(r.code != -1);
  return r;
}

}  // namespace gantrycal::test
