// Handing the allocator's free memory back to the system.
//
// The motif binary links tcmalloc, which keeps freed pages for reuse (first-touch page faults
// made fresh allocations slow under glibc, docs/performance.md): fast, but a training step's freed
// activations stay in the resident set into the next step. release_free_memory() returns them
// (MallocExtension_ReleaseFreeMemory under tcmalloc, malloc_trim(0) under glibc): called once per
// optimizer step, it costs a few page faults per step and keeps the step's peak at what is live.
#pragma once

namespace motif {

void release_free_memory();

}  // namespace motif
