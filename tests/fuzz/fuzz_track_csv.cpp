// Fuzz target: coefficient tracks (read_track_csv).
#include "track/track_csv.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  dh::fuzz::read_as_file(data, size, ".csv", [](const auto& path) { dh::read_track_csv(path); });
  return 0;
}
