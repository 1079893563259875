#include "common/runtime.h"

#include <ATen/Parallel.h>

#include <cstdlib>
#include <string>
#include <thread>

namespace motif {
namespace {
int g_threads = 1;
}

void configure_threads(int threads) {
  if (threads <= 0) {
    if (const char* env = std::getenv("MOTIF_THREADS")) threads = std::atoi(env);
  }
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  at::set_num_threads(threads);
  g_threads = threads;
}

int configured_threads() { return g_threads; }

}  // namespace motif
