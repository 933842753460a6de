// How the vdb_segment process asks glibc's malloc to manage its heap (see
// docs/benchmarks.md, "Heap settings of the tool").
#pragma once

namespace vdbseg::cli {

/// @brief Keeps freed memory in the process and backs the heap with
///        transparent huge pages where the kernel offers them.
///
/// Each stage of the pipeline allocates arrays of megabytes (the neighbour
/// graph, the fronts' scratch buffers) and frees them again. With glibc's
/// defaults those blocks are handed back to the kernel when freed and
/// faulted in again, one 4 KiB page at a time, by the next stage. Call it
/// once, first thing in main(): the library itself leaves the heap to its
/// host program. Does nothing that can fail visibly: where a setting is
/// refused, malloc keeps its default; without glibc it does nothing.
void configureHeap();

} // namespace vdbseg::cli
