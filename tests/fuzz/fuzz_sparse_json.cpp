// Fuzz target: sparse.json, the sparse model (read_sparse_model_json, nlohmann::json underneath).
#include "formats/sparse_model_json.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  dh::fuzz::read_as_file(data, size, ".json", [](const auto& path) { dh::read_sparse_model_json(path); });
  return 0;
}
