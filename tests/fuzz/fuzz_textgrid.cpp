// Fuzz target: Praat TextGrids, long and short text forms, UTF-8 and UTF-16 (read_textgrid).
#include "formats/phoneme_io.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  dh::fuzz::read_as_file(data, size, ".TextGrid", [](const auto& path) { dh::read_textgrid(path); });
  return 0;
}
