#include "kernels/threads.h"

#include <ATen/Parallel.h>
#include <unistd.h>

#include <cstdlib>
#include <string>
#include <thread>

#include "kernels/blas_gemm.h"
#include "kernels/blas_threads.h"

namespace motif {
namespace {
int g_threads = 1;          // the count in force
int g_override = 0;         // --threads
int g_run_threads = 0;      // the last configure_threads arguments
bool g_run_onednn = false;
bool g_configured = false;

void apply_policy() {
  int threads = g_override > 0 ? g_override : g_run_threads;
  if (threads <= 0) {
    if (const char* env = std::getenv("MOTIF_THREADS")) threads = std::atoi(env);
  }
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  // LibTorch's GEMMs go to the system BLAS. OpenBLAS's pthread build ignores at::set_num_threads
  // and runs its own pool; its OpenMP build follows omp_set_num_threads (so it keeps ATen's count).
  set_openblas_threads(threads);
  const bool own_pool = openblas_threading() == OpenBlasThreading::pthreads;
  const bool onednn_gemms = g_run_onednn || onednn_sgemm();  // fp32 products on oneDNN (kernels/fp32_gemm.h)
  const int aten = own_pool && !onednn_gemms ? 1 : threads;
  if (at::get_num_threads() != aten) at::set_num_threads(aten);
  g_threads = threads;
}

}  // namespace

void configure_threads(int threads, bool onednn_gemms) {
  g_run_threads = threads;
  g_run_onednn = onednn_gemms;
  g_configured = true;
  apply_policy();
}

void set_thread_override(int threads) {
  g_override = std::max(0, threads);
  if (g_configured) apply_policy();
}

void reapply_thread_policy() {
  if (g_configured) apply_policy();
}

int aten_threads() { return at::get_num_threads(); }

int configured_threads() { return g_threads; }

void reexec_for_openmp_waiting(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr || onednn_sgemm_loaded()) return;
  ::setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
  ::execv("/proc/self/exe", argv);  // returns only on failure: carry on with active waiting
}

}  // namespace motif
