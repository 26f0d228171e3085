#!/usr/bin/env bash
# Installs the Debian 12 packages densehead needs, skipping apt entirely when they are all present.
# Usage: tools/install-deps.sh [build|test]   (test = build + the checking tools the tests call)
set -euo pipefail
build_packages=(cmake g++ ninja-build pkg-config doctest-dev libeigen3-dev libglm-dev libnanoflann-dev
  libembree-dev libtinygltf-dev nlohmann-json3-dev libstb-dev libtinyobjloader-dev libopenexr-dev
  libcli11-dev libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers vulkan-validationlayers-dev glslang-tools spirv-tools
  libglfw3-dev libimgui-dev libsdl2-dev fonts-dejavu-core ffmpeg libespeak-ng-dev)
test_packages=(xvfb xauth openexr openimageio-tools nodejs npm praat)
packages=("${build_packages[@]}")
[ "${1:-build}" = test ] && packages+=("${test_packages[@]}")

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
