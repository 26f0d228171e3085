// Fuzz target: model.glb, the dense model (read_dense_model_glb).
#include "formats/dense_model_io.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  dh::fuzz::read_as_file(data, size, ".glb", [](const auto& path) { dh::read_dense_model_glb(path); });
  return 0;
}
