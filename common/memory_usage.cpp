#include "common/memory_usage.h"

#include <cstdlib>
#include <cstring>
#include <fstream>

#include "common/log.h"

namespace motif {

MemoryUsage memory_usage() {
  MemoryUsage u;
  std::ifstream status("/proc/self/status");
  std::string key;
  while (status >> key) {
    int64_t* field = key == "VmRSS:"     ? &u.resident_kib
                     : key == "RssAnon:" ? &u.anonymous_kib
                     : key == "RssFile:" ? &u.file_kib
                     : key == "VmHWM:"   ? &u.peak_kib
                                         : nullptr;
    if (field != nullptr) status >> *field;
    status.ignore(1 << 16, '\n');
  }
  return u;
}

int64_t anonymous_huge_pages_kib() {
  std::ifstream rollup("/proc/self/smaps_rollup");
  std::string key;
  int64_t kib = 0;
  while (rollup >> key) {
    if (key == "AnonHugePages:") rollup >> kib;
    rollup.ignore(1 << 16, '\n');
  }
  return kib;
}

std::string format_memory(const MemoryUsage& u) {
  constexpr double kGiB = 1024.0 * 1024.0;  // KiB per GiB
  return fmt::format("RSS {:.2f} GiB (heap {:.2f} + mapped {:.2f}), peak {:.2f} GiB", u.resident_kib / kGiB,
                     u.anonymous_kib / kGiB, u.file_kib / kGiB, u.peak_kib / kGiB);
}

void trace_memory(const char* what) {
  static const bool enabled = [] {
    const char* v = std::getenv("MOTIF_MEMORY_TRACE");
    return v != nullptr && *v != '\0' && std::strcmp(v, "0") != 0;
  }();
  if (enabled) log_info("memory after {}: {}", what, format_memory(memory_usage()));
}

}  // namespace motif
