// Atomic output: every file the project writes goes through here, so a failed or interrupted write never
// leaves a half-written file under the final name. Data goes to "<path>.tmp-<pid>" in the same folder and
// is renamed over <path> only once it is complete and flushed.
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <string_view>

namespace dh {

// Writes `bytes` to `path` atomically. Throws dh::Error naming the path when the folder is missing or not
// writable, or the disk is full; the temporary file is removed in that case.
void write_file_atomic(const std::filesystem::path& path, std::span<const std::byte> bytes);
void write_file_atomic(const std::filesystem::path& path, std::string_view text);

// For writers that stream (EXR through a library, large PLY): call `temp_path()`, let the library write
// there, then `commit()`. Destroying an uncommitted AtomicFile removes the temporary.
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path final_path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::filesystem::path& temp_path() const { return temp_path_; }
  const std::filesystem::path& final_path() const { return final_path_; }
  void commit();  // rename temp -> final; throws dh::Error on failure

 private:
  std::filesystem::path final_path_;
  std::filesystem::path temp_path_;
  bool committed_ = false;
  int pending_slot_ = -1;  // where remove_pending_temporaries() finds temp_path_
};

// Reads a whole file; throws dh::Error("PATH: cannot open ...") when it cannot.
std::string read_file_bytes(const std::filesystem::path& path);

// Removes the temporary file of every AtomicFile not yet committed nor destroyed. Async-signal-safe
// (unlink(2) only, no allocation): for a signal handler that ends the process.
void remove_pending_temporaries() noexcept;

}  // namespace dh
