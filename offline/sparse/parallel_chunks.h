// A fixed split of work into chunks, run on a few threads. Results that are combined chunk by chunk in
// chunk order come out bit-identical whatever the number of threads (the sparse stage must be
// deterministic), because the split never depends on the thread count.
#pragma once

#include <algorithm>
#include <exception>
#include <functional>
#include <thread>
#include <vector>

namespace dh {

inline int resolve_thread_count(int requested) {
  if (requested > 0) return requested;
  const unsigned hardware = std::thread::hardware_concurrency();
  return hardware == 0 ? 1 : static_cast<int>(hardware);
}

// [begin, end) of chunk `chunk` when `count` items are split into `chunks` nearly equal parts.
inline std::pair<int, int> chunk_range(int count, int chunks, int chunk) {
  const long long begin = static_cast<long long>(count) * chunk / chunks;
  const long long end = static_cast<long long>(count) * (chunk + 1) / chunks;
  return {static_cast<int>(begin), static_cast<int>(end)};
}

// Calls fn(chunk) for every chunk in [0, chunks), thread k taking chunks k, k + threads, … . The first
// exception thrown by any call is rethrown here once all threads have finished.
inline void for_each_chunk(int chunks, int threads, const std::function<void(int)>& fn) {
  threads = std::max(1, std::min(threads, chunks));
  if (threads == 1) {
    for (int c = 0; c < chunks; ++c) fn(c);
    return;
  }
  std::vector<std::exception_ptr> errors(threads);
  auto worker = [&](int k) {
    try {
      for (int c = k; c < chunks; c += threads) fn(c);
    } catch (...) {
      errors[k] = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  for (int k = 1; k < threads; ++k) pool.emplace_back(worker, k);
  worker(0);
  for (auto& t : pool) t.join();
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace dh
