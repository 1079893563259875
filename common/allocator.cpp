#include "common/allocator.h"

#include <malloc.h>

// Declared weak: present when tcmalloc is linked (the motif binary), null otherwise (tests,
// sanitizer builds, which keep their own allocators).
extern "C" void MallocExtension_ReleaseFreeMemory(void) __attribute__((weak));
extern "C" int MallocExtension_GetNumericProperty(const char* property, size_t* value) __attribute__((weak));

namespace motif {

size_t allocator_free_bytes() {
  if (MallocExtension_GetNumericProperty != nullptr) {
    size_t bytes = 0;
    return MallocExtension_GetNumericProperty("tcmalloc.pageheap_free_bytes", &bytes) != 0 ? bytes : 0;
  }
  return mallinfo2().fordblks;
}

bool release_free_memory(size_t at_least) {
  if (allocator_free_bytes() < at_least) return false;
  if (MallocExtension_ReleaseFreeMemory != nullptr) {
    MallocExtension_ReleaseFreeMemory();
  } else {
    malloc_trim(0);
  }
  return true;
}

}  // namespace motif
