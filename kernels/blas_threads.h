// OpenBLAS's own thread count, found at run time (dlsym) so another BLAS is simply left alone.
//
// OpenBLAS splits every GEMM above a small fixed size over all its threads, which on this machine
// halves the speed of the skinny and small GEMMs MotIF is full of (LoRA's r=8 products, the
// per-prompt 90x64x90 attention blocks): [990,512]x[512,8] runs at 28 GFLOP/s on two threads and
// 56 on one, [90,64]x[64,90] at 45 and 75, while the big linears need both (170 vs 95).
#pragma once

#include "kernels/fused_or_reference.h"

namespace motif {

enum class OpenBlasThreading { absent, sequential, pthreads, openmp };

// Which OpenBLAS is loaded (openblas_get_parallel), `absent` for another BLAS.
OpenBlasThreading openblas_threading();

// Sets OpenBLAS's thread count (no-op without OpenBLAS).
void set_openblas_threads(int threads);

// The current thread counts: OpenBLAS's, and OpenMP's for the calling thread (0 when not loaded).
int openblas_threads();
int openmp_threads();

// A library's thread count for a scope, restored after: a no-op when the library is not loaded
// (null functions), for threads <= 0, or when the count is already there.
class ThreadCountScope {
 public:
  ThreadCountScope(int (*get)(), void (*set)(int), int threads);
  ~ThreadCountScope();
  ThreadCountScope(const ThreadCountScope&) = delete;
  ThreadCountScope& operator=(const ThreadCountScope&) = delete;

 private:
  void (*set_)(int) = nullptr;
  int previous_ = 0;  // 0: nothing to restore
};

// OpenBLAS's thread count for a scope.
struct BlasThreads : ThreadCountScope {
  explicit BlasThreads(int threads);
};

// OpenMP's thread count for a scope (the calling thread's; oneDNN's GEMMs follow it).
struct OpenMpThreads : ThreadCountScope {
  explicit OpenMpThreads(int threads);
};

// 1 (small GEMMs on one thread each, side by side) with the fused kernels, 0 (leave the count
// alone) with the reference ones. On oneDNN too: the per-prompt 90x64x90 attention blocks and the
// causal kernel's per-head blocks side by side beat 2-thread GEMMs in order (medium-336, two
// alternating pairs of runs: train +3-8%, score +4-8%).
inline int small_gemm_threads() { return fused(Kernel::small_gemm_threads) ? 1 : 0; }

// The scope for GEMMs too small to gain from a second thread — the per-prompt attention blocks,
// 90x64x90 — while small_gemm_threads() says so (fused kernels).
struct SmallGemmScope {
  SmallGemmScope() : blas(small_gemm_threads()), omp(small_gemm_threads()) {}
  BlasThreads blas;
  OpenMpThreads omp;
};

// Skinny GEMMs (LoRA's rank-r products): OpenBLAS halves them on two threads, oneDNN does not
// ([990,512]·[512,8]: OpenBLAS 58 GFLOP/s on one thread, 30 on two; oneDNN 73 on one, 133 on two).
struct SkinnyGemmScope : BlasThreads {
  SkinnyGemmScope() : BlasThreads(small_gemm_threads()) {}
};

}  // namespace motif
