# Sourced by the tools scripts: the environment Vulkan needs on a machine without a GPU (Mesa lavapipe).
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/densehead-runtime-$(id -u)}"
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
lvp=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json
if [ -z "${VK_DRIVER_FILES:-}" ] && [ -f "$lvp" ] && ! ls /usr/share/vulkan/icd.d/ 2>/dev/null | grep -qv lvp_icd; then
  export VK_DRIVER_FILES="$lvp"
fi
