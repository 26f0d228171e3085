// Fuzz target: TRC marker captures (read_trc).
#include "formats/marker_io.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  dh::fuzz::read_as_file(data, size, ".trc", [](const auto& path) { dh::read_trc(path); });
  return 0;
}
