#!/usr/bin/env bash
# Installs the Debian 12 packages densehead needs, skipping apt entirely when they are all present.
# Usage: tools/install-deps.sh [build|test|fuzz|peer]   (test = build + the checking tools the tests call and
# the fuzz tree's compiler; fuzz = build + clang with libFuzzer, for tools/fuzz.sh; peer = build + node and
# Chromium for the three.js peer benchmark, tools/bench_peer.sh)
set -euo pipefail
build_packages=(cmake g++ ninja-build pkg-config doctest-dev libeigen3-dev libglm-dev libnanoflann-dev
  libembree-dev libtinygltf-dev nlohmann-json3-dev libstb-dev libtinyobjloader-dev libopenexr-dev
  libcli11-dev libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers vulkan-validationlayers-dev glslang-tools spirv-tools
  libglfw3-dev libimgui-dev libsdl2-dev fonts-dejavu-core ffmpeg libespeak-ng-dev)
fuzz_packages=(clang libclang-rt-14-dev)  # libFuzzer and the sanitizer runtimes of Debian 12's clang 14
test_packages=(xvfb xauth openexr openimageio-tools nodejs npm praat "${fuzz_packages[@]}")
peer_packages=(nodejs npm chromium)
packages=("${build_packages[@]}")
[ "${1:-build}" = test ] && packages+=("${test_packages[@]}")
[ "${1:-build}" = fuzz ] && packages+=("${fuzz_packages[@]}")
[ "${1:-build}" = peer ] && packages+=("${peer_packages[@]}")

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# node/npm may come from elsewhere (a newer nodejs); accept any working ones.
if command -v node >/dev/null && command -v npm >/dev/null; then
  missing=("${missing[@]/nodejs}"); missing=("${missing[@]/npm}")
fi
read -r -a missing <<<"${missing[*]}"
if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "install-deps: all ${#packages[@]} packages present"
fi
