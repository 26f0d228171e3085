// Fuzz target: glTF meshes, .gltf text or .glb binary (read_gltf_mesh, tinygltf underneath).
#include "formats/mesh_io.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // .gltf: the reader takes a file starting with "glTF" as binary, anything else as JSON text.
  dh::fuzz::read_as_file(data, size, ".gltf", [](const auto& path) { dh::read_gltf_mesh(path); });
  return 0;
}
