#!/usr/bin/env bash
# The whole test suite: installs what is missing (Debian 12, as root), builds (Release) and runs every test,
# then builds again with AddressSanitizer + UndefinedBehaviorSanitizer and runs every test there too.
# Any failing test or any sanitizer report fails the command. Both passes replay the committed inputs of the
# readers' fuzz targets (CTest "fuzz replay: …", tests/fuzz); DENSEHEAD_TEST_FUZZ_SECONDS=N also builds the
# libFuzzer targets (clang, build/fuzz) and fuzzes each for N seconds: off by default, as it does not fit in
# CI's 30 minutes on 2 cores (README, Fuzzing: what it costs).
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
tools/install-deps.sh test
source tools/env.sh
# The glTF validator and three.js for the model tests: fetched while the first build compiles (it waits
# on the network, not the CPU); the tests wait for it.
npm_pid=
if [ -f tests/node/package-lock.json ] && [ ! -d tests/node/node_modules ]; then
  (cd tests/node && npm ci --no-audit --no-fund --loglevel=error) &
  npm_pid=$!
fi
jobs=$(nproc)

echo "== Release build and tests"
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build/release -j "$jobs"
if [ -n "$npm_pid" ]; then wait "$npm_pid" || { echo "npm ci failed (tests/node)" >&2; exit 1; }; fi
ctest --test-dir build/release --output-on-failure -j "$jobs"

echo "== AddressSanitizer + UndefinedBehaviorSanitizer build and tests"
# -Og rather than -O1: on a fresh clone (2 cores) the build takes ~100 s less and the tests ~60 s more.
cmake -S . -B build/sanitize -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-Og -g1" -DDENSEHEAD_SANITIZE=ON \
  -DDENSEHEAD_BENCHMARKS=OFF >/dev/null
cmake --build build/sanitize -j "$jobs"
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=1:strict_string_checks=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
export LSAN_OPTIONS="suppressions=$PWD/tools/lsan.supp:print_suppressions=0"
# The longest numerical validations run in the Release pass only (`// ctest: one-process, release-only`: the
# lip closure on the unseen set-up, the set-up variants, the sample hold-out, the teeth clearance, and the
# dense sample's figures, 192 s here); the code they exercise runs here through the head-parts build of the
# sample (every build stage, the painted dots included), the CLI, dense synthetic and sparse tests.
ctest --test-dir build/sanitize --output-on-failure -j "$jobs" -LE release_only

if [ "${DENSEHEAD_TEST_FUZZ_SECONDS:-0}" -gt 0 ]; then
  echo "== libFuzzer targets of the readers: ${DENSEHEAD_TEST_FUZZ_SECONDS} s each"
  bash tools/fuzz.sh "$DENSEHEAD_TEST_FUZZ_SECONDS"
fi

echo "== all tests passed in $(( $(date +%s) - start )) s"
