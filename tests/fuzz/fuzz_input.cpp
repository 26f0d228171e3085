#include "fuzz_input.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>

namespace dh::fuzz {

namespace fs = std::filesystem;

namespace {

struct PrivateFolder {
  fs::path path;
  PrivateFolder() {
    std::error_code ec;
    const fs::path base = fs::is_directory("/dev/shm", ec) && ::access("/dev/shm", W_OK) == 0
                              ? fs::path("/dev/shm")
                              : fs::temp_directory_path();
    path = base / ("densehead-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(path);
  }
  ~PrivateFolder() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

}  // namespace

fs::path input_file(const std::uint8_t* data, std::size_t size, const std::string& extension) {
  static const PrivateFolder folder;
  const fs::path path = folder.path / ("input" + extension);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f || (size > 0 && std::fwrite(data, 1, size, f) != size) || std::fclose(f) != 0) {
    std::fprintf(stderr, "fuzz: cannot write the input to %s\n", path.c_str());
    std::abort();
  }
  return path;
}

void report_finding(const std::string& what) {
  std::fprintf(stderr, "fuzz: %s\n", what.c_str());
  std::abort();
}

}  // namespace dh::fuzz
