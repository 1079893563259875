// Handing the allocator's free memory back to the system.
//
// The motif binary links tcmalloc, which keeps freed pages for reuse (first-touch page faults
// made fresh allocations slow under glibc, docs/performance.md): fast, but a 7B training step's
// freed activations (~3 GiB) stay in the resident set into the next step. Returning free pages
// costs those first-touch faults again on the next step, which small models pay dearly for
// (medium-336: a 0.41 s step became 1.15 s), so only a large free pool is returned.
#pragma once

#include <cstddef>

namespace motif {

// Free pages held by the allocator: tcmalloc's page heap (tcmalloc.pageheap_free_bytes), glibc's
// free arena bytes otherwise.
size_t allocator_free_bytes();

// Returns the free pages to the system (MallocExtension_ReleaseFreeMemory under tcmalloc,
// malloc_trim(0) under glibc) when at least `at_least` bytes are free; true if it did.
bool release_free_memory(size_t at_least);

}  // namespace motif
