// Fuzz target: marker CSV captures (read_marker_csv).
#include "formats/marker_io.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  dh::fuzz::read_as_file(data, size, ".csv", [](const auto& path) { dh::read_marker_csv(path); });
  return 0;
}
