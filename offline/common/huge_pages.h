// Large fresh buffers (the T × 3N aligned copy: ~100 MB at paper scale) are paid for in page faults on first
// touch: 25 000 faults of 4 KB each, which on a virtual machine cost more than the arithmetic of the whole
// sparse stage. Asking for transparent huge pages on such a buffer before touching it (Linux madvise
// MADV_HUGEPAGE, honoured when /sys/kernel/mm/transparent_hugepage/enabled is "madvise" or "always") turns
// them into ~50 faults of 2 MB. Elsewhere, or when the kernel says no, it is a harmless no-op.
#pragma once

#include <cstddef>
#include <cstdint>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace dh {

inline void advise_huge_pages(void* data, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(data) + bytes) & ~(kHuge - 1);
  if (end > begin) (void)madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

}  // namespace dh
