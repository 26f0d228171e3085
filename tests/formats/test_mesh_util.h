// Helpers for the mesh format tests: a fresh output folder per test and byte-level file building.
#pragma once

#include <doctest/doctest.h>

#include <bit>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "common/error.h"

namespace dh::test {

inline std::filesystem::path mesh_test_dir(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(DENSEHEAD_TEST_OUTPUT_DIR) / "meshes" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline void write_bytes(const std::filesystem::path& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  REQUIRE(out.good());
}

// Appends a value in little or big endian byte order.
template <typename T>
void put(std::string& out, T value, bool big_endian = false) {
  char b[sizeof(T)];
  std::memcpy(b, &value, sizeof(T));
  if (big_endian == (std::endian::native == std::endian::little))
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  out.append(b, sizeof(T));
}

// Runs `f`, expects a dh::Error whose message contains every one of `parts`.
template <typename F>
void check_error(F&& f, std::initializer_list<std::string_view> parts) {
  try {
    f();
    FAIL("expected a dh::Error");
  } catch (const dh::Error& e) {
    const std::string message = e.what();
    INFO("message: " << message);
    for (const std::string_view part : parts) CHECK(message.find(part) != std::string::npos);
  }
}

}  // namespace dh::test
