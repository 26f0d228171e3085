// The fuzz targets' shared part. Each target (fuzz_<reader>.cpp) hands libFuzzer's bytes to one reader of
// offline/: through a real file when the reader takes a path (every such reader reads its file whole with
// read_file_bytes, so one write per input costs little), directly when it has a bytes overload.
//
// The contract checked is the project's rule for bad input: a reader may reject the bytes only with a
// dh::Error whose message names the file. Anything else is a finding and aborts the process, so libFuzzer
// (or the replay runner, fuzz_replay.cpp) reports it: another exception type, an error that does not name
// the file, a crash, a sanitizer report, an allocation over -malloc_limit_mb (tools/fuzz.sh).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <exception>
#include <string>
#include <typeinfo>

#include "common/error.h"

namespace dh::fuzz {

// Writes the input to `input<extension>` in this process's private folder (under /dev/shm when there is
// one, else the temporary folder; removed at exit) and returns its path. The extension picks the format
// for readers that choose by it.
std::filesystem::path input_file(const std::uint8_t* data, std::size_t size, const std::string& extension);

// Why the process aborts: the reader broke the contract above (stderr says how).
[[noreturn]] void report_finding(const std::string& what);

// Runs `read`; returns when it succeeds or throws a dh::Error naming `file`, aborts otherwise.
template <typename Read>
void expect_only_file_errors(const std::string& file, const Read& read) {
  try {
    read();
  } catch (const dh::Error& e) {
    if (std::string(e.what()).find(file) == std::string::npos)
      report_finding("the reader's error does not name the file " + file + ": " + e.what());
  } catch (const std::exception& e) {
    report_finding(std::string("the reader threw ") + typeid(e).name() + " instead of dh::Error: " + e.what());
  }
}

// The common case: the reader called on the input written as a file with `extension`.
template <typename Reader>
void read_as_file(const std::uint8_t* data, std::size_t size, const std::string& extension, const Reader& reader) {
  const std::filesystem::path path = input_file(data, size, extension);
  expect_only_file_errors(path.string(), [&] { reader(path); });
}

}  // namespace dh::fuzz
