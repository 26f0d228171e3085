// Fuzz target: HTK label files (read_htk_lab).
#include "formats/phoneme_io.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  dh::fuzz::read_as_file(data, size, ".lab", [](const auto& path) { dh::read_htk_lab(path); });
  return 0;
}
