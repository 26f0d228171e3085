// Fuzz target: C3D marker captures (read_c3d, which decodes the header and parameters as inspect_c3d does).
#include "formats/marker_io.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  dh::fuzz::read_as_file(data, size, ".c3d", [](const auto& path) { dh::read_c3d(path); });
  return 0;
}
