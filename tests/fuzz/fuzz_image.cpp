// Fuzz target: PNG and JPEG images (decode_image, stb_image underneath).
#include "formats/mesh_io.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The bytes overload the glTF readers use for embedded textures; read_image is read_file_bytes + this.
  const std::string name = "input.png";
  dh::fuzz::expect_only_file_errors(name, [&] { dh::decode_image(std::span(data, size), name); });
  return 0;
}
