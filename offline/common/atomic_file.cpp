#include "common/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "common/error.h"

namespace dh {

namespace fs = std::filesystem;

namespace {

// The temporaries being written, for remove_pending_temporaries(): fixed slots (no allocation, so a
// signal handler can walk them), claimed by AtomicFile and released on commit or destruction. A path that
// does not fit, or a 65th file at once, is simply not listed (its temporary then survives a signal).
struct PendingSlot {
  std::atomic<bool> used{false};
  std::atomic<bool> ready{false};
  char path[4096] = {};
};
PendingSlot pending[64];

int claim_pending(const fs::path& temp) {
  const std::string& s = temp.native();
  if (s.size() >= sizeof(PendingSlot::path)) return -1;
  for (int i = 0; i < 64; ++i) {
    bool expected = false;
    if (!pending[i].used.compare_exchange_strong(expected, true)) continue;
    std::memcpy(pending[i].path, s.c_str(), s.size() + 1);
    pending[i].ready.store(true);
    return i;
  }
  return -1;
}

void release_pending(int slot) {
  if (slot < 0) return;
  pending[slot].ready.store(false);
  pending[slot].used.store(false);
}

}  // namespace

AtomicFile::AtomicFile(fs::path final_path) : final_path_(std::move(final_path)) {
  const fs::path folder = final_path_.has_parent_path() ? final_path_.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    throw Error(final_path_.string() + ": cannot write: folder '" + folder.string() + "' does not exist");
  temp_path_ = final_path_;
  temp_path_ += ".tmp-" + std::to_string(::getpid());
  pending_slot_ = claim_pending(temp_path_);
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_path_, ec);
  }
  release_pending(pending_slot_);
}

void AtomicFile::commit() {
  std::error_code ec;
  fs::rename(temp_path_, final_path_, ec);
  if (ec) throw Error(final_path_.string() + ": cannot write: " + ec.message());
  committed_ = true;
  release_pending(pending_slot_);
  pending_slot_ = -1;
}

void write_file_atomic(const fs::path& path, std::span<const std::byte> bytes) {
  AtomicFile file(path);
  std::FILE* f = std::fopen(file.temp_path().c_str(), "wb");
  if (!f) throw Error(path.string() + ": cannot write: " + std::strerror(errno));
  const size_t written = bytes.empty() ? 0 : std::fwrite(bytes.data(), 1, bytes.size(), f);
  bool ok = written == bytes.size() && std::fflush(f) == 0;
  int saved_errno = errno;
  if (std::fclose(f) != 0 && ok) {
    ok = false;
    saved_errno = errno;
  }
  if (!ok) throw Error(path.string() + ": cannot write: " + std::strerror(saved_errno));
  file.commit();
}

void write_file_atomic(const fs::path& path, std::string_view text) {
  write_file_atomic(path, std::as_bytes(std::span<const char>(text.data(), text.size())));
}

void remove_pending_temporaries() noexcept {
  for (PendingSlot& slot : pending)
    if (slot.ready.load()) ::unlink(slot.path);
}

std::string read_file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": cannot open for reading");
  // Sized once from the file's length (a stream buffer grows by copies); read to the end either way, so a
  // file that grows or shrinks meanwhile still comes back whole.
  std::string bytes;
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(path, ec);
  if (!ec) {
    bytes.resize(static_cast<std::size_t>(size));
    in.read(bytes.data(), static_cast<std::streamsize>(size));
    bytes.resize(static_cast<std::size_t>(in.gcount()));
    if (in.eof() || in.peek() == std::ifstream::traits_type::eof()) return bytes;
    in.clear();
  }
  std::ostringstream rest;
  rest << in.rdbuf();
  return bytes.append(std::move(rest).str());
}

}  // namespace dh
