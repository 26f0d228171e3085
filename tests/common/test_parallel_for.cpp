// parallel_for, the library's one thread pool: every index exactly once whatever the thread count, an
// exception thrown on a worker thread reaches the caller with its type and message (the smallest failing
// index's), and `threads = 0` means the hardware's thread count.
#include <doctest/doctest.h>

#include <atomic>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "common/error.h"
#include "common/parallel_for.h"

TEST_CASE("parallel_for: every index is visited exactly once, for any thread count") {
  for (const int threads : {0, 1, 2, 3, 8, 64}) {
    for (const int count : {0, 1, 2, 7, 1000}) {
      std::vector<std::atomic<int>> visits(static_cast<std::size_t>(count));
      for (auto& v : visits) v = 0;
      dh::parallel_for(count, threads, [&](int i) { ++visits[static_cast<std::size_t>(i)]; });
      int wrong = 0;
      for (const auto& v : visits) wrong += v.load() != 1;
      INFO("threads " << threads << ", count " << count);
      CHECK(wrong == 0);
    }
  }
}

TEST_CASE("parallel_for: the work really runs on several threads, the caller's among them") {
  std::mutex mutex;
  std::set<std::thread::id> ids;
  std::atomic<int> waiting{0};
  dh::parallel_for(4, 4, [&](int) {
    {
      const std::lock_guard lock(mutex);
      ids.insert(std::this_thread::get_id());
    }
    // Hold every call until four are running at once: only four threads can get past this.
    ++waiting;
    while (waiting.load() < 4) std::this_thread::yield();
  });
  CHECK(ids.size() == 4);
  CHECK(ids.count(std::this_thread::get_id()) == 1);
}

TEST_CASE("parallel_for: an exception on a worker thread reaches the caller with its type and message") {
  const std::thread::id caller = std::this_thread::get_id();
  std::atomic<bool> thrown_on_worker{false};
  std::atomic<int> waiting{0};
  auto run = [&] {
    dh::parallel_for(2, 2, [&](int i) {
      // Both calls run at once (each waits for the other), one on the caller's thread and one on the
      // worker: throw from the worker's.
      ++waiting;
      while (waiting.load() < 2) std::this_thread::yield();
      if (std::this_thread::get_id() != caller) {
        thrown_on_worker = true;
        throw dh::Error("scan " + std::to_string(i) + ": the ray caster refused it");
      }
    });
  };
  std::string message;
  try {
    run();
  } catch (const dh::Error& e) {
    message = e.what();
  }
  CHECK(thrown_on_worker.load());
  CHECK((message == "scan 0: the ray caster refused it" || message == "scan 1: the ray caster refused it"));
}

TEST_CASE("parallel_for: with several failing indices the smallest one's exception is rethrown") {
  for (const int threads : {1, 2, 4}) {
    std::atomic<int> calls{0};
    INFO("threads " << threads);
    // Indices 3 and 5 fail. Indices are handed out in increasing order and one handed out always runs, so
    // whenever 5 runs 3 runs too: 3's exception is the one rethrown, whatever the scheduling.
    constexpr int kCount = 1000000;
    CHECK_THROWS_WITH_AS(dh::parallel_for(kCount, threads,
                                          [&](int i) {
                                            ++calls;
                                            if (i == 3 || i == 5)
                                              throw std::out_of_range("index " + std::to_string(i));
                                          }),
                         "index 3", std::out_of_range);
    // The threads stop taking new indices after a failure: not all of them ran.
    CHECK(calls.load() < kCount);
    if (threads == 1) CHECK(calls.load() == 4);
  }
}

TEST_CASE("parallel_for: threads = 0 is the hardware's thread count, > 0 is itself") {
  const unsigned hardware = std::thread::hardware_concurrency();
  CHECK(dh::resolve_thread_count(0) == (hardware == 0 ? 1 : static_cast<int>(hardware)));
  CHECK(dh::resolve_thread_count(-3) == dh::resolve_thread_count(0));
  CHECK(dh::resolve_thread_count(1) == 1);
  CHECK(dh::resolve_thread_count(5) == 5);
}

TEST_CASE("chunk_range splits 0 .. count - 1 into contiguous chunks that cover it once") {
  for (const int count : {0, 1, 15, 16, 17, 39000}) {
    int next = 0;
    for (int c = 0; c < 16; ++c) {
      const auto [begin, end] = dh::chunk_range(count, 16, c);
      CHECK(begin == next);
      CHECK(end >= begin);
      CHECK(end - begin <= count / 16 + 1);
      next = end;
    }
    CHECK(next == count);
  }
}
