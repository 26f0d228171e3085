// Fuzz target: PLY meshes, ascii and binary (read_ply).
#include "formats/mesh_io.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  dh::fuzz::read_as_file(data, size, ".ply", [](const auto& path) { dh::read_ply(path); });
  return 0;
}
