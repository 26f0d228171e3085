// A test's own output folder, DENSEHEAD_TEST_OUTPUT_DIR/<name> (created), so tests running side by side do
// not write over each other's files. (tests/<area>/ files include "common/test_output.h".)
#pragma once

#include <filesystem>
#include <string>

namespace dh::test {

inline std::filesystem::path output_dir(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(DENSEHEAD_TEST_OUTPUT_DIR) / name;
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace dh::test
