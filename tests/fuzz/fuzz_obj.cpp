// Fuzz target: OBJ meshes (read_obj, tinyobjloader underneath).
#include "formats/mesh_io.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  dh::fuzz::read_as_file(data, size, ".obj", [](const auto& path) { dh::read_obj(path); });
  return 0;
}
