#include "HeapSettings.h"

#include <cstdint>
#include <cstdlib> // first: a C library header defines __GLIBC__

#ifdef __GLIBC__
#include <malloc.h>
#include <sys/mman.h>
#endif

namespace vdbseg::cli {

namespace {

constexpr int kMiB = 1 << 20;
/// Blocks below this come from the heap, not from a mapping of their own
/// that free() unmaps (glibc's default starts at 128 KiB).
constexpr int kMmapThreshold = 512 * kMiB;
/// Free memory at the top of the heap kept before trimming (default 128 KiB).
constexpr int kTrimThreshold = 1024 * kMiB;
/// Extra room the heap grows by each time it grows.
constexpr int kTopPad = 64 * kMiB;
/// Heap reserved up front and marked for huge pages; reserving costs address
/// space only, as a page is backed when first written.
constexpr std::size_t kHugePageReserve = std::size_t(256) * kMiB;
constexpr std::uintptr_t kHugePage = std::uintptr_t(2) * kMiB;

} // namespace

void configureHeap()
{
#ifdef __GLIBC__
    mallopt(M_MMAP_THRESHOLD, kMmapThreshold);
    mallopt(M_TRIM_THRESHOLD, kTrimThreshold);
    mallopt(M_TOP_PAD, kTopPad);
    // With the kernel's transparent huge pages in "madvise" mode (Debian's
    // default) only advised ranges get them: grow the heap once, advise it,
    // and free it again; without trimming it stays mapped for what follows.
    void* block = std::malloc(kHugePageReserve);
    if (block == nullptr) return;
    const auto first = reinterpret_cast<std::uintptr_t>(block);
    const std::uintptr_t begin = (first + kHugePage - 1) & ~(kHugePage - 1);
    const std::uintptr_t end = (first + kHugePageReserve) & ~(kHugePage - 1);
    if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
    std::free(block);
#endif
}

} // namespace vdbseg::cli
