// The independent tools the tests check our files with (Praat, the Khronos glTF validator and three.js under
// node, ffmpeg): the test command (tools/test.sh) installs every one of them, so a missing one fails the test
// that needs it, as a missing Xvfb does, rather than letting it pass without checking anything.
#pragma once

#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace dh::test {

inline bool command_exists(const std::string& command) {
  return std::system(("command -v " + command + " > /dev/null 2>&1").c_str()) == 0;
}

// REQUIREs the program on PATH, naming the Debian package that has it.
inline void require_command(const std::string& command, const std::string& package) {
  REQUIRE_MESSAGE(command_exists(command), command << " is not installed (Debian: " << package
                                                   << "; tools/install-deps.sh test installs it)");
}

// REQUIREs node and the npm packages of tests/node (the glTF validator, three.js).
inline std::filesystem::path require_node_modules() {
  require_command("node", "nodejs");
  const std::filesystem::path node_dir = std::filesystem::path(DENSEHEAD_SOURCE_DIR) / "tests/node";
  for (const char* module : {"gltf-validator", "three"})
    REQUIRE_MESSAGE(std::filesystem::exists(node_dir / "node_modules" / module),
                    (node_dir / "node_modules" / module).string()
                        << " is missing: run `npm ci` in tests/node (tools/test.sh does)");
  return node_dir;
}

}  // namespace dh::test
