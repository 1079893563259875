#include "common/runtime.h"

#include <ATen/Parallel.h>
#include <dlfcn.h>
#include <unistd.h>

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
  // LibTorch's GEMMs go to the system BLAS. OpenBLAS's pthread build ignores at::set_num_threads
  // and would run its own pool beside ATen's OpenMP one (4 busy threads on 2 cores); set it too.
  using SetThreads = void (*)(int);
  if (auto set = reinterpret_cast<SetThreads>(::dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) set(threads);
  g_threads = threads;
}

int configured_threads() { return g_threads; }

void reexec_with_passive_openmp_waiting(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;
  ::setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
  ::execv("/proc/self/exe", argv);  // returns only on failure: carry on with active waiting
}

}  // namespace motif
