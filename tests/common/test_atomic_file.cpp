#include <doctest/doctest.h>

#include <filesystem>
#include <string>

#include "common/atomic_file.h"
#include "common/error.h"

namespace fs = std::filesystem;

static fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(DENSEHEAD_TEST_OUTPUT_DIR) / "common" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST_CASE("write_file_atomic writes the bytes and leaves no temporary") {
  const fs::path dir = fresh_dir("atomic_ok");
  dh::write_file_atomic(dir / "a.txt", std::string_view("hello\n"));
  CHECK(dh::read_file_bytes(dir / "a.txt") == "hello\n");
  int entries = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) ++entries;
  CHECK(entries == 1);
}

TEST_CASE("write_file_atomic replaces an existing file only when complete") {
  const fs::path dir = fresh_dir("atomic_replace");
  dh::write_file_atomic(dir / "a.txt", std::string_view("old"));
  dh::write_file_atomic(dir / "a.txt", std::string_view("new"));
  CHECK(dh::read_file_bytes(dir / "a.txt") == "new");
}

TEST_CASE("write_file_atomic into a missing folder names the path and writes nothing") {
  const fs::path dir = fresh_dir("atomic_missing");
  const fs::path target = dir / "no_such_folder" / "a.txt";
  try {
    dh::write_file_atomic(target, std::string_view("x"));
    FAIL("expected dh::Error");
  } catch (const dh::Error& e) {
    CHECK(std::string(e.what()).find(target.string()) != std::string::npos);
    CHECK(std::string(e.what()).find("does not exist") != std::string::npos);
  }
  CHECK(!fs::exists(target));
}

TEST_CASE("an uncommitted AtomicFile removes its temporary and keeps the old file") {
  const fs::path dir = fresh_dir("atomic_abandon");
  dh::write_file_atomic(dir / "keep.txt", std::string_view("original"));
  {
    dh::AtomicFile file(dir / "keep.txt");
    dh::write_file_atomic(file.temp_path(), std::string_view("partial"));
    CHECK(fs::exists(file.temp_path()));
  }  // destroyed without commit(), as when a writer throws half-way
  CHECK(dh::read_file_bytes(dir / "keep.txt") == "original");
  int entries = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) ++entries;
  CHECK(entries == 1);
}

TEST_CASE("read_file_bytes names a missing file") {
  CHECK_THROWS_WITH_AS(dh::read_file_bytes("/nonexistent/x.bin"),
                       doctest::Contains("/nonexistent/x.bin"), dh::Error);
}
