#!/usr/bin/env bash
# The main job on the bundled sample: installs what is missing (Debian 12, as root), builds (Release) and
# runs `densehead demo`, which writes everything into out/demo/.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh build
source tools/env.sh
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release -DDENSEHEAD_BENCHMARKS=OFF >/dev/null
cmake --build build/release --target densehead
build/release/player/densehead demo --out out/demo "$@"
