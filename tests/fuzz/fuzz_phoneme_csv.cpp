// Fuzz target: phoneme timelines as CSV (read_phoneme_csv).
#include "formats/phoneme_io.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  dh::fuzz::read_as_file(data, size, ".csv", [](const auto& path) { dh::read_phoneme_csv(path); });
  return 0;
}
