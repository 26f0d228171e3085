#!/usr/bin/env bash
# One libFuzzer target (tests/fuzz/fuzz_NAME.cpp): loads and runs its committed inputs (corpus/NAME and
# regressions/NAME: one that crashes ends the run at once), then fuzzes for SECONDS, and prints one line:
# seconds, executions, executions/s, coverage (cov: edges, ft: features), findings (inputs saved under
# WORK/artifacts/ by this run: crash-, leak-, timeout- or oom-) and slow inputs (slow-unit-: over 10 s, saved
# for a look, not a failure). Exit status non-zero on a finding.
# Used by the fuzz tree's CTest tests (tools/test.sh) and by tools/fuzz.sh, so both fuzz alike.
#
# Usage: tests/fuzz/run_target.sh FUZZER NAME SECONDS WORK MALLOC_LIMIT_MB [TIMEOUT_S]
#   -max_len=65536: inputs up to 64 KiB (the seeds are smaller; enough for every format's structures).
#   -malloc_limit_mb: the largest single allocation allowed, sized in tests/fuzz/CMakeLists.txt so that a
#     reader allocating far more than a 64 KiB file can hold is reported (as an out-of-memory finding).
#   -rss_limit_mb=2048: the whole process (ASan's shadow and quarantine included).
#   -timeout=TIMEOUT_S (default 10): an input taking longer is a hang (wall clock: allow for the sanitizers'
#     ~40× slowdown and a loaded machine).
set -uo pipefail
fuzzer=$1 name=$2 seconds=$3 work=$4 malloc_limit_mb=$5 timeout_s=${6:-10}
source_dir=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$work/corpus" "$work/artifacts"
inputs=("$source_dir/corpus/$name")
[ -d "$source_dir/regressions/$name" ] && inputs+=("$source_dir/regressions/$name")
log=$work/fuzz.log
stamp=$work/started
: >"$stamp"
"$fuzzer" -max_total_time="$seconds" -max_len=65536 -timeout="$timeout_s" -rss_limit_mb=2048 \
  -malloc_limit_mb="$malloc_limit_mb" -print_final_stats=1 -artifact_prefix="$work/artifacts/" \
  "$work/corpus" "${inputs[@]}" >"$log" 2>&1
status=$?
stat() { grep -o "stat::$1: *[0-9]*" "$log" | grep -o '[0-9]*$' | tail -1; }
last() { grep -o "$1: [0-9]*" "$log" | tail -1 | grep -o '[0-9]*$'; }
new_inputs() { find "$work/artifacts" -type f -newer "$stamp" "$@"; }
findings=$(new_inputs ! -name 'slow-unit-*' | wc -l)
printf '%-16s %5s s  %9s execs  %6s execs/s  cov %5s  ft %6s  corpus %5s  findings %s  slow %s\n' "$name" \
  "$(grep -o 'Done [0-9]* runs in [0-9]*' "$log" | grep -o '[0-9]*$' || echo '?')" "$(stat number_of_executed_units)" \
  "$(stat average_exec_per_sec)" "$(last cov)" "$(last ft)" "$(last corp)" "$findings" \
  "$(new_inputs -name 'slow-unit-*' | wc -l)"
if [ "$status" -ne 0 ] || [ "$findings" -ne 0 ]; then
  echo "$name: finding (libFuzzer exit $status), log $log; the input: $(new_inputs ! -name 'slow-unit-*' | head -3 | tr '\n' ' ')"
  grep -m1 -B2 -A30 -E '^==[0-9]+==|^fuzz: |ERROR: libFuzzer|SUMMARY' "$log" | head -60
  exit 1
fi
