#!/usr/bin/env bash
# The three.js peer benchmark (issue 18): installs what is missing (Debian 12, as root: Chromium, node),
# fetches three.js and playwright-core (tests/bench/peer, npm ci), builds bench_peer_ours (Release) and runs
# tests/bench/peer/run_peer.mjs: the same face in our engine and in three.js, interleaved round by round.
# Usage: tools/bench_peer.sh [--frames 60] [--rounds 5] [--msaa 4|1]   (arguments go to run_peer.mjs)
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh peer
source tools/env.sh
(cd tests/bench/peer && npm ci --no-audit --no-fund --loglevel=error)
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build/release --target bench_peer_ours
lscpu | grep -E "Model name|^CPU\(s\)" | sed 's/  */ /g'
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
node tests/bench/peer/run_peer.mjs --ours build/release/tests/bench/bench_peer_ours "$@"
