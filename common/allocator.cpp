#include "common/allocator.h"

#include <malloc.h>

// Declared weak: present when tcmalloc is linked (the motif binary), null otherwise (tests,
// sanitizer builds, which keep their own allocators).
extern "C" void MallocExtension_ReleaseFreeMemory(void) __attribute__((weak));

namespace motif {

void release_free_memory() {
  if (MallocExtension_ReleaseFreeMemory != nullptr) {
    MallocExtension_ReleaseFreeMemory();
  } else {
    malloc_trim(0);
  }
}

}  // namespace motif
