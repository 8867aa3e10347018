#pragma once
// Internal to gantrycal::filters: large buffers that a loader fills once, right after allocating
// them (a capture's cloud, a file's decoded data). On Linux the first write to each fresh 4 KiB
// page is a page fault; on the VM of docs/benchmarks.md that costs ~15 us a page, ~300 ms for a
// 5 MP cloud before a point is computed. Asking for transparent huge pages on such a buffer
// (where the system enables them on request: /sys/kernel/mm/transparent_hugepage/enabled is
// "madvise" on Debian 12) lets the kernel fault it in 2 MiB at a time. Only advice: where huge
// pages are off or unavailable nothing changes.
#include <cstddef>
#include <cstdint>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace gantrycal::filters::detail {

/// Advises huge pages for the whole 2 MiB pages inside [p, p + bytes) of a buffer not yet
/// written; buffers below 8 MiB are left alone.
inline void adviseHugePages(const void* p, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  if (p == nullptr || bytes < 4 * kHuge) return;
  const auto first = reinterpret_cast<std::uintptr_t>(p);
  const std::uintptr_t begin = (first + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t end = (first + bytes) & ~(kHuge - 1);
  if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);  // advice: errors ignored
#else
  (void)p;
  (void)bytes;
#endif
}

}  // namespace gantrycal::filters::detail
