#include "common/mapped_pages.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <iterator>
#include <map>
#include <mutex>
#include <vector>

namespace motif {
namespace {

struct Mappings {
  std::mutex mutex;
  std::map<uintptr_t, uintptr_t> ranges;  // begin → end
};

// Never destroyed: a file held by a static (a model kept for the process's life) unregisters its
// mapping during static destruction, after a function-local static registry would have gone.
Mappings& mappings() {
  static auto* m = new Mappings;
  return *m;
}

// Whether [b, e) lies inside one registered range; the caller holds the mutex.
bool inside_a_mapping(const Mappings& m, uintptr_t b, uintptr_t e) {
  auto it = m.ranges.upper_bound(b);
  if (it == m.ranges.begin()) return false;
  it = std::prev(it);
  return b >= it->first && e <= it->second;
}

}  // namespace

void register_file_mapping(const void* begin, size_t bytes) {
  auto& m = mappings();
  std::lock_guard<std::mutex> lock(m.mutex);
  const auto b = reinterpret_cast<uintptr_t>(begin);
  m.ranges[b] = b + bytes;
}

void unregister_file_mapping(const void* begin) {
  auto& m = mappings();
  std::lock_guard<std::mutex> lock(m.mutex);
  m.ranges.erase(reinterpret_cast<uintptr_t>(begin));
}

bool in_file_mapping(const void* data, size_t bytes) {
  const auto b = reinterpret_cast<uintptr_t>(data);
  auto& m = mappings();
  std::lock_guard<std::mutex> lock(m.mutex);
  return bytes > 0 && inside_a_mapping(m, b, b + bytes);
}

bool drop_mapped_pages(const void* data, size_t bytes) {
  const auto b = reinterpret_cast<uintptr_t>(data);
  const uintptr_t e = b + bytes;
  auto& m = mappings();
  std::lock_guard<std::mutex> lock(m.mutex);  // the mapping cannot go while we advise
  if (bytes == 0 || !inside_a_mapping(m, b, e)) return false;
  // Whole pages inside the range only: a neighbour's bytes on a shared page stay resident.
  const auto page = static_cast<uintptr_t>(::sysconf(_SC_PAGESIZE));
  const uintptr_t first = (b + page - 1) / page * page;
  const uintptr_t last = e / page * page;
  if (last <= first) return true;
  // /proc/self/pagemap, one u64 per page: bit 63 present, bit 62 swapped, bit 61 file page.
  const int fd = ::open("/proc/self/pagemap", O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  bool ok = true;
  uintptr_t run = first;  // start of the current run of file-backed (or absent) pages
  const auto release = [&](uintptr_t end) {
    if (end > run) ok &= ::madvise(reinterpret_cast<void*>(run), end - run, MADV_DONTNEED) == 0;
  };
  std::vector<uint64_t> entries(4096);
  for (uintptr_t at = first; at < last && ok;) {
    const size_t n = std::min<size_t>(entries.size(), (last - at) / page);
    const auto offset = static_cast<off_t>(at / page * sizeof(uint64_t));
    if (::pread(fd, entries.data(), n * sizeof(uint64_t), offset) != static_cast<ssize_t>(n * sizeof(uint64_t))) {
      ok = false;
      break;
    }
    for (size_t i = 0; i < n; ++i, at += page) {
      const uint64_t v = entries[i];
      const bool own = ((v >> 63) & 1) ? !((v >> 61) & 1) : ((v >> 62) & 1);  // copied on write, or swapped
      if (own) {  // this process's copy: keep it, release what came before
        release(at);
        run = at + page;
      }
    }
  }
  if (ok) release(last);
  ::close(fd);
  return ok;
}

}  // namespace motif
