// The one thread pool of the library: parallel_for runs fn(0) … fn(count − 1) on a few threads and carries
// the first exception a call throws back to the caller's thread, so an error in a worker is the same error
// as on the caller's thread (never std::terminate).
//
// Deterministic results: which thread runs which index is left to timing, so fn(i) must write only outputs
// of its own (index i's slot, chunk i's partial sums); results combined in index order afterwards are then
// bit-identical whatever `threads` is. For reductions over many items, split them into a fixed number of
// chunks (chunk_range) that never depends on the thread count.
#pragma once

#include <functional>
#include <utility>

namespace dh {

// The number of threads `requested` stands for, everywhere in the library: > 0 is itself, 0 (or less)
// is std::thread::hardware_concurrency() (1 where that is unknown).
int resolve_thread_count(int requested);

// Calls fn(i) once for every i in [0, count), on min(resolve_thread_count(threads), count) threads, the
// caller's thread being one of them (threads = 1: a plain loop on the caller's thread, in index order).
// Returns when every thread has finished. When calls throw, the threads stop taking new indices, and the
// exception of the smallest index that threw is rethrown here, unchanged, after all threads have joined
// (with one bad item, the error is that item's whatever the thread count).
void parallel_for(int count, int threads, const std::function<void(int)>& fn);

// [begin, end) of chunk `chunk` when `count` items are split into `chunks` nearly equal parts.
inline std::pair<int, int> chunk_range(int count, int chunks, int chunk) {
  const long long begin = static_cast<long long>(count) * chunk / chunks;
  const long long end = static_cast<long long>(count) * (chunk + 1) / chunks;
  return {static_cast<int>(begin), static_cast<int>(end)};
}

}  // namespace dh
