// Fuzz target: WAV audio (parse_wav).
#include "formats/wav_io.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The bytes overload; read_wav is read_file_bytes + this.
  const std::string name = "input.wav";
  dh::fuzz::expect_only_file_errors(name, [&] {
    dh::parse_wav(std::span(reinterpret_cast<const std::byte*>(data), size), name);
  });
  return 0;
}
