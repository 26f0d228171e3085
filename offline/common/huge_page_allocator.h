// An allocator for buffers of megabytes that are filled once and then read at random: on Linux it asks the
// kernel for transparent huge pages (madvise MADV_HUGEPAGE), elsewhere it is plain malloc.
//
// Why: the first touch of each 4 KB page of a fresh buffer costs a page fault. On this project's virtual
// machines one costs about 9 µs (16.8 MB filled in 36 ms; 2.2 ms with huge pages), and the texture slide
// allocates 45 images of 4 MB (15 scans × 3 levels at 1024²). Its lookups, a few hundred thousand patches
// spread over those images, also miss the TLB less on 2 MB pages.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <new>

#include "common/huge_pages.h"

namespace dh {

template <class T>
struct HugePageAllocator {
  using value_type = T;
  // Below this a buffer is an ordinary allocation: a huge page holds 2 MB.
  static constexpr std::size_t kHugePage = std::size_t{2} << 20;

  HugePageAllocator() = default;
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) {}

  T* allocate(std::size_t n) {
    const std::size_t bytes = n * sizeof(T);
    if (bytes < kHugePage) {
      if (void* p = std::malloc(bytes > 0 ? bytes : 1)) return static_cast<T*>(p);
      throw std::bad_alloc();
    }
    // Aligned to a huge page; only its whole huge pages are advised, so that the kernel does not clear a
    // third 2 MB page for the last few kB of a 4.2 MB image (its tail gets ordinary pages).
    void* p = nullptr;
    if (posix_memalign(&p, kHugePage, bytes) != 0 || !p) throw std::bad_alloc();
    advise_huge_pages(p, bytes);  // advice only: where refused, ordinary pages
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t) noexcept {
    std::free(p);
  }

  template <class U>
  bool operator==(const HugePageAllocator<U>&) const {
    return true;
  }
};

}  // namespace dh
