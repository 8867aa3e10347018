#!/usr/bin/env bash
# ctest's fuzz:<name> test: runs one libFuzzer target for a bounded time from its seed corpus.
#   run_fuzzer.sh FUZZER SEED_CORPUS WORK_DIR SECONDS
# New inputs go to WORK_DIR/corpus (never into the source tree). A finding (crash, sanitizer
# report, leak, timeout, out-of-memory) fails the test; the input is kept in WORK_DIR/findings and
# the message says how to reproduce it and where to keep it as a regression test once fixed.
set -euo pipefail
fuzzer="$1" seeds="$2" work="$3" seconds="$4"
name="$(basename "$fuzzer")"
mkdir -p "$work/corpus" "$work/findings"
# A fixed seed (GANTRYCAL_FUZZ_SEED, default 1): the same binary and corpus explore the same
# inputs in every CI run, so a red run can be replayed; set another seed to explore further.
if "$fuzzer" -seed="${GANTRYCAL_FUZZ_SEED:-1}" -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 -timeout=20 \
     -print_final_stats=1 -artifact_prefix="$work/findings/" "$work/corpus" "$seeds"; then
  echo "$name: no finding in ${seconds} s"
  exit 0
fi
echo "FUZZ FINDING in $name. Input(s) kept in $work/findings:" >&2
ls -l "$work/findings" >&2 || true
echo "Reproduce: $fuzzer <file>. Once fixed, copy the file into $seeds/regressions/ so every build replays it." >&2
exit 1
