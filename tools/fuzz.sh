#!/usr/bin/env bash
# Fuzzes every reader of offline/ (tests/fuzz/: C3D, TRC, marker CSV, PLY, OBJ, glTF, model.glb, PNG/JPEG,
# TextGrid, HTK .lab, MBROLA .pho, phoneme CSV, track CSV, viseme table, WAV, sparse.json) with libFuzzer +
# AddressSanitizer + UndefinedBehaviorSanitizer, in its own tree build/fuzz (clang).
#
# Usage: tools/fuzz.sh [SECONDS-PER-TARGET [TARGET…]]      (default: 60 s, every target)
#   FUZZ_JOBS=N   targets run N at a time (default: the number of cores)
# Prints one line per target (tests/fuzz/run_target.sh): seconds, executions, executions/s, coverage
# (cov: edges, ft: features), corpus size, findings. The inputs it keeps are in
# build/fuzz/tests/fuzz/work/TARGET/corpus (fed to the next run), a finding's input in …/artifacts, the
# whole libFuzzer log in …/fuzz.log. Exit status 1 when any target found something.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
[ $# -gt 0 ] && shift
tools/install-deps.sh fuzz
source tools/env.sh
CC=clang CXX=clang++ cmake -S . -B build/fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1" -DDENSEHEAD_FUZZ=ON -DDENSEHEAD_FUZZ_SECONDS="$seconds" >/dev/null
cmake --build build/fuzz -j "$(nproc)"
# The targets as CTest knows them ("fuzz: NAME"), each run through run_target.sh with the seconds above.
if [ $# -gt 0 ]; then
  pattern="^fuzz: ($(IFS='|'; echo "$*"))\$"
else
  pattern='^fuzz: '
fi
ctest --test-dir build/fuzz -R "$pattern" -j "${FUZZ_JOBS:-$(nproc)}" --output-on-failure -V 2>&1 |
  grep -E '^[0-9]+: [a-z_0-9]+ +[0-9?]+ s |finding|^ *[0-9]+/[0-9]+ Test|^[0-9]+% tests' | sed -E 's/^[0-9]+: //'
