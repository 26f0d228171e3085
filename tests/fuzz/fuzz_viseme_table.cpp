// Fuzz target: viseme tables (read_viseme_table).
#include "track/viseme_table.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  dh::fuzz::read_as_file(data, size, ".visemes", [](const auto& path) { dh::read_viseme_table(path); });
  return 0;
}
