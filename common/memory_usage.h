// This process's memory as the kernel counts it (/proc/self/status), for progress lines and the
// memory trace of a training step:
//   resident   VmRSS    pages in RAM now: anonymous (the heap: trainable state, activations,
//                       allocator caches) + file-backed (mapped checkpoint pages, shared with the
//                       page cache)
//   peak       VmHWM    the largest VmRSS so far (what GNU time's %M reports)
#pragma once

#include <cstdint>
#include <string>

namespace motif {

struct MemoryUsage {
  int64_t resident_kib = 0;
  int64_t anonymous_kib = 0;
  int64_t file_kib = 0;
  int64_t peak_kib = 0;
};

// Zeros where /proc is unavailable.
MemoryUsage memory_usage();

// Anonymous memory on transparent huge pages (AnonHugePages of /proc/self/smaps_rollup; the
// kernel walks every mapping for it, so not for every step); 0 where unavailable.
int64_t anonymous_huge_pages_kib();

// "RSS 18.31 GiB (heap 5.12 + mapped 13.19), peak 20.60 GiB".
std::string format_memory(const MemoryUsage& usage);

// With MOTIF_MEMORY_TRACE set (any value but 0), logs "memory after WHAT: ..." at info level;
// otherwise nothing (one getenv).
void trace_memory(const char* what);

}  // namespace motif
