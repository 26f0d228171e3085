// Fuzz target: MBROLA .pho files (read_mbrola_pho).
#include "formats/phoneme_io.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  dh::fuzz::read_as_file(data, size, ".pho", [](const auto& path) { dh::read_mbrola_pho(path); });
  return 0;
}
