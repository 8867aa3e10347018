// peak_rss OUT_FILE PROGRAM ARGS...: runs PROGRAM, waits for it and writes "<exit code> <peak
// resident set in kB>" to OUT_FILE. gantrycal_bench measures the tool's peak memory through it:
// Linux carries the RSS high-water mark of the process that execs into the new program, so a
// child spawned straight from the (large) benchmark process would report the benchmark's own
// footprint; a grandchild started from this small program reports only its own.
#include <cstdio>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s OUT_FILE PROGRAM [ARGS...]\n", argv[0]);
    return 2;
  }
  const pid_t pid = ::fork();
  if (pid < 0) return 2;
  if (pid == 0) {
    ::execv(argv[2], argv + 2);
    std::perror("peak_rss: exec");
    ::_exit(127);
  }
  int status = 0;
  rusage usage{};
  if (::wait4(pid, &status, 0, &usage) != pid) return 2;
  std::FILE* out = std::fopen(argv[1], "w");
  if (!out) return 2;
  std::fprintf(out, "%d %ld\n", WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status), usage.ru_maxrss);
  std::fclose(out);
  return 0;
}
