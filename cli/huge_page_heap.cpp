#include "cli/huge_page_heap.h"

#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>

#ifdef MOTIF_WITH_TCMALLOC
#include <gperftools/malloc_extension.h>
#endif

namespace motif::cli {
namespace {

enum class HeapPages { kUnset, kHuge, kSmall, kNoTcmalloc };
HeapPages heap_pages = HeapPages::kUnset;

bool huge_pages_wanted() {
  const char* v = std::getenv("MOTIF_HUGE_PAGES");
  return v == nullptr || std::strcmp(v, "0") != 0;
}

// The kernel's setting, the bracketed word of /sys/kernel/mm/transparent_hugepage/enabled
// ("always [madvise] never" -> "madvise"); empty where the file is absent.
std::string kernel_thp_mode() {
  std::ifstream f("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string line;
  std::getline(f, line);
  const auto open = line.find('['), close = line.find(']');
  return open != std::string::npos && close != std::string::npos && close > open
             ? line.substr(open + 1, close - open - 1)
             : "";
}

#ifdef MOTIF_WITH_TCMALLOC
// Forwards to tcmalloc's own system allocator (sbrk, then mmap) and advises what it returns.
class AdvisingSysAllocator : public SysAllocator {
 public:
  AdvisingSysAllocator(SysAllocator* next, int advice) : next_(next), advice_(advice) {}

  void* Alloc(size_t size, size_t* actual_size, size_t alignment) override {
    void* p = next_->Alloc(size, actual_size, alignment);
    if (p != nullptr) {
      // madvise wants a page-aligned start; tcmalloc's ranges are, but round to be sure.
      const auto page = static_cast<uintptr_t>(::sysconf(_SC_PAGESIZE));
      const auto begin = reinterpret_cast<uintptr_t>(p);
      const auto end = begin + (actual_size != nullptr ? *actual_size : size);
      const auto aligned = (begin + page - 1) / page * page;
      // Advice is a hint: a kernel without THP says EINVAL and the range stays on 4 KiB pages.
      if (end > aligned) ::madvise(reinterpret_cast<void*>(aligned), end - aligned, advice_);
    }
    return p;
  }

 private:
  SysAllocator* next_;
  int advice_;
};
#endif

}  // namespace

void use_huge_page_heap() {
  if (heap_pages != HeapPages::kUnset) return;
#ifdef MOTIF_WITH_TCMALLOC
  const bool huge = huge_pages_wanted();
  auto* extension = MallocExtension::instance();
  // Lives as long as the process: tcmalloc may ask for memory until the last free.
  static AdvisingSysAllocator advising(extension->GetSystemAllocator(), huge ? MADV_HUGEPAGE : MADV_NOHUGEPAGE);
  extension->SetSystemAllocator(&advising);
  heap_pages = huge ? HeapPages::kHuge : HeapPages::kSmall;
#else
  heap_pages = HeapPages::kNoTcmalloc;
#endif
}

std::string heap_pages_description() {
  const std::string mode = kernel_thp_mode();
  switch (heap_pages) {
    case HeapPages::kHuge:
      return mode == "never" || mode.empty() ? "4 KiB pages (the kernel's transparent huge pages are off)"
                                             : "transparent huge pages (kernel: " + mode + ")";
    case HeapPages::kSmall:
      return "4 KiB pages (MOTIF_HUGE_PAGES=0)";
    case HeapPages::kNoTcmalloc:
      return "the build's allocator (no tcmalloc)";
    case HeapPages::kUnset:
      break;
  }
  return "4 KiB pages";
}

}  // namespace motif::cli
