// The allocator for the texture slide's images: large buffers aligned to whole huge pages, small ones
// ordinary, both holding what is written to them.
#include <doctest/doctest.h>

#include <cstdint>
#include <numeric>
#include <vector>

#include "common/huge_page_allocator.h"

TEST_CASE("huge page allocator: a large buffer starts on a 2 MB boundary and keeps its values") {
  using Allocator = dh::HugePageAllocator<float>;
  std::vector<float, Allocator> big(3u << 20);  // 12 MB
  CHECK(reinterpret_cast<std::uintptr_t>(big.data()) % Allocator::kHugePage == 0);
  std::iota(big.begin(), big.end(), 0.0f);
  CHECK(big[0] == 0.0f);
  CHECK(big[123457] == 123457.0f);
  CHECK(big.back() == static_cast<float>(big.size() - 1));
  // Grown past its capacity, it moves to a new buffer with the same values.
  big.resize(big.size() + 1, -1.0f);
  CHECK(reinterpret_cast<std::uintptr_t>(big.data()) % Allocator::kHugePage == 0);
  CHECK(big[123457] == 123457.0f);
  CHECK(big.back() == -1.0f);
}

TEST_CASE("huge page allocator: a small buffer is an ordinary allocation") {
  std::vector<double, dh::HugePageAllocator<double>> small(1000, 2.5);
  CHECK(small.size() == 1000);
  CHECK(std::accumulate(small.begin(), small.end(), 0.0) == doctest::Approx(2500.0));
  std::vector<double, dh::HugePageAllocator<double>> empty;
  empty.reserve(0);
  CHECK(empty.empty());
}
