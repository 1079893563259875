#include "common/fault_points.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>

namespace motif {
namespace {

struct Settings {
  long kill_at = 0;  // 0: never
  bool trace = false;
  Settings() {
    if (const char* k = std::getenv("MOTIF_KILL_AT")) kill_at = std::strtol(k, nullptr, 10);
    // MOTIF_KILL_RANK=R: only the data-parallel worker with RANK=R (distributed/world.h) is killed.
    const char* only = std::getenv("MOTIF_KILL_RANK");
    const char* rank = std::getenv("RANK");
    if (only != nullptr && std::strtol(only, nullptr, 10) != (rank != nullptr ? std::strtol(rank, nullptr, 10) : 0)) {
      kill_at = 0;
    }
    if (const char* t = std::getenv("MOTIF_FAULT_TRACE")) trace = *t != '\0' && *t != '0';
  }
};

const Settings& settings() {
  static const Settings s;
  return s;
}

std::atomic<long> g_reached{0};

}  // namespace

void fault_point(const char* what) {
  const auto& s = settings();
  if (s.kill_at == 0 && !s.trace) return;
  const long n = ++g_reached;
  if (s.trace) std::fprintf(stderr, "fault point %ld: %s\n", n, what);
  if (n == s.kill_at) ::kill(::getpid(), SIGKILL);
}

}  // namespace motif
