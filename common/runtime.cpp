#include "common/runtime.h"

#include <ATen/Parallel.h>
#include <unistd.h>

#include <cstdlib>
#include <string>
#include <thread>

#include "common/blas_gemm.h"
#include "common/blas_threads.h"

namespace motif {
namespace {
int g_threads = 1;
int g_explicit_threads = 0;
}

void configure_threads(int threads, bool onednn_gemms) {
  if (threads > 0) g_explicit_threads = threads;
  if (threads <= 0) threads = g_explicit_threads;
  if (threads <= 0) {
    if (const char* env = std::getenv("MOTIF_THREADS")) threads = std::atoi(env);
  }
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  // LibTorch's GEMMs go to the system BLAS. OpenBLAS's pthread build ignores at::set_num_threads
  // and runs its own pool; its OpenMP build follows omp_set_num_threads (so it keeps ATen's count).
  set_openblas_threads(threads);
  const bool own_pool = openblas_threading() == OpenBlasThreading::pthreads;
  onednn_gemms = onednn_gemms || onednn_sgemm();  // fp32 products on oneDNN (common/fp32_gemm.h)
  const int aten = own_pool && !onednn_gemms ? 1 : threads;
  if (at::get_num_threads() != aten) at::set_num_threads(aten);
  g_threads = threads;
}

int aten_threads() { return at::get_num_threads(); }

int configured_threads() { return g_threads; }

void reexec_for_openmp_waiting(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr || onednn_sgemm_loaded()) return;
  ::setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
  ::execv("/proc/self/exe", argv);  // returns only on failure: carry on with active waiting
}

}  // namespace motif
