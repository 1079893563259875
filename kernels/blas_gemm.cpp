#include "kernels/blas_gemm.h"

#include <dlfcn.h>

#include <atomic>
#include <chrono>
#include <limits>

#include "common/error.h"
#include "kernels/batch_invariant.h"
#include "kernels/blas_threads.h"
#include "kernels/fused_or_reference.h"
#include "kernels/gemm_profile.h"

namespace motif {
namespace {

using Sgemm = void (*)(const char* transa, const char* transb, const int* m, const int* n, const int* k,
                       const float* alpha, const float* a, const int* lda, const float* b, const int* ldb,
                       const float* beta, float* c, const int* ldc);
// oneDNN's C API (dnnl.h, v2): row-major, dnnl_dim_t = int64_t, returns dnnl_status_t (0: success).
using DnnlSgemm = int (*)(char transa, char transb, int64_t m, int64_t n, int64_t k, float alpha, const float* a,
                          int64_t lda, const float* b, int64_t ldb, float beta, float* c, int64_t ldc);

using DnnlBf16Gemm = int (*)(char transa, char transb, int64_t m, int64_t n, int64_t k, float alpha,
                            const uint16_t* a, int64_t lda, const uint16_t* b, int64_t ldb, float beta, float* c,
                            int64_t ldc);

DnnlBf16Gemm dnnl_bf16_gemm() {
  static const DnnlBf16Gemm f = reinterpret_cast<DnnlBf16Gemm>(::dlsym(RTLD_DEFAULT, "dnnl_gemm_bf16bf16f32"));
  return f;
}

Sgemm blas_sgemm() {
  static const Sgemm f = reinterpret_cast<Sgemm>(::dlsym(RTLD_DEFAULT, "sgemm_"));
  MOTIF_CHECK(f != nullptr, "BLAS: sgemm_ is not loaded in this process (LibTorch links it through libblas.so.3)");
  return f;
}

DnnlSgemm dnnl_sgemm() {
  static const DnnlSgemm f = reinterpret_cast<DnnlSgemm>(::dlsym(RTLD_DEFAULT, "dnnl_sgemm"));
  return f;
}

int blas_int(int64_t v, const char* what) {
  MOTIF_CHECK(v >= 0 && v <= std::numeric_limits<int>::max(), "gemm_rows: {} = {} does not fit BLAS's int", what, v);
  return static_cast<int>(v);
}

}  // namespace

bool onednn_sgemm_loaded() { return dnnl_sgemm() != nullptr; }

bool onednn_sgemm() { return onednn_sgemm_loaded() && fused(Kernel::onednn_gemm); }

namespace {

std::atomic<bool> g_widened_bf16{false};

bool cpu_runs_dnnl_bf16_gemm() {
  static const bool runs = [] {
    if (dnnl_bf16_gemm() == nullptr) return false;
    const uint16_t one = 0x3f80;  // 1.0 in bf16
    float c = 0.0f;
    return dnnl_bf16_gemm()('N', 'N', 1, 1, 1, 1.0f, &one, 1, &one, 1, 0.0f, &c, 1) == 0 && c == 1.0f;
  }();
  return runs;
}

}  // namespace

bool bf16_gemm_kernel() { return fused(Kernel::bf16_gemm); }

bool native_bf16_gemm() { return !g_widened_bf16.load(std::memory_order_relaxed) && cpu_runs_dnnl_bf16_gemm(); }

ScopedWidenedBf16Gemm::ScopedWidenedBf16Gemm() : previous_(g_widened_bf16.exchange(true)) {}
ScopedWidenedBf16Gemm::~ScopedWidenedBf16Gemm() { g_widened_bf16.store(previous_); }

namespace {

// A non-empty inner dimension and row strides that hold op(a) [m, k], op(b) [k, n] and c [m, n].
void check_strides(const char* what, bool trans_a, bool trans_b, int64_t m, int64_t n, int64_t k, int64_t lda,
                   int64_t ldb, int64_t ldc) {
  MOTIF_CHECK(k > 0, "{}: empty inner dimension", what);
  MOTIF_CHECK(ldc >= n && lda >= (trans_a ? m : k) && ldb >= (trans_b ? k : n),
              "{}: row strides {}/{}/{} too small for [{}, {}]·[{}, {}]", what, lda, ldb, ldc, m, k, k, n);
}

// Runs the product; while the GEMM profile records, times it into the row of `call` (its shape,
// engine and threads filled in).
template <typename F>
void run_recorded(GemmShapeTime call, F&& product) {
  if (!gemm_profile::recording()) {
    product();
    return;
  }
  const auto start = std::chrono::steady_clock::now();
  product();
  call.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  gemm_profile::record(call);
}

GemmShapeTime shape_of(bool trans_a, bool trans_b, int64_t m, int64_t n, int64_t k) {
  GemmShapeTime call;
  call.m = m, call.n = n, call.k = k, call.trans_a = trans_a, call.trans_b = trans_b;
  return call;
}

void gemm_rows_unrecorded(bool trans_a, bool trans_b, int64_t m, int64_t n, int64_t k, float alpha, const float* a,
                          int64_t lda, const float* b, int64_t ldb, float beta, float* c, int64_t ldc) {
  check_strides("gemm_rows", trans_a, trans_b, m, n, k, lda, ldb, ldc);
  const char ta = trans_a ? 'T' : 'N', tb = trans_b ? 'T' : 'N';
  if (onednn_sgemm()) {
    const int status = dnnl_sgemm()(ta, tb, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc);
    MOTIF_CHECK(status == 0, "oneDNN: dnnl_sgemm failed (status {}) on [{}, {}]·[{}, {}]", status, m, k, k, n);
    return;
  }
  // Row-major C = op(A)·op(B) is column-major Cᵀ = op(B)ᵀ·op(A)ᵀ, and a row-major matrix is its
  // transpose in column-major: so B comes first, each with its own flag.
  const int mi = blas_int(m, "m"), ni = blas_int(n, "n"), ki = blas_int(k, "k");
  const int la = blas_int(lda, "lda"), lb = blas_int(ldb, "ldb"), lc = blas_int(ldc, "ldc");
  blas_sgemm()(&tb, &ta, &ni, &mi, &ki, &alpha, b, &lb, a, &la, &beta, c, &lc);
}

}  // namespace

void gemm_rows(bool trans_a, bool trans_b, int64_t m, int64_t n, int64_t k, float alpha, const float* a,
               int64_t lda, const float* b, int64_t ldb, float beta, float* c, int64_t ldc) {
  if (m == 0 || n == 0) return;
  auto call = shape_of(trans_a, trans_b, m, n, k);
  call.onednn = onednn_sgemm();
  call.threads = call.onednn ? openmp_threads() : openblas_threads();
  if (batch_invariant_products()) {
    call.threads = 1;
    call.m = kInvariantRowTile;
    for_invariant_tiles(trans_a, m, n, k, a, lda, beta, c, ldc, [&](const float* ta, int64_t tlda, float* tc, int64_t tldc) {
      run_recorded(call, [&] {
        gemm_rows_unrecorded(trans_a, trans_b, kInvariantRowTile, n, k, alpha, ta, tlda, b, ldb, beta, tc, tldc);
      });
    });
    return;
  }
  run_recorded(call, [&] { gemm_rows_unrecorded(trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, beta, c, ldc); });
}

void bf16_gemm_rows(bool trans_a, bool trans_b, int64_t m, int64_t n, int64_t k, float alpha, const uint16_t* a,
                    int64_t lda, const uint16_t* b, int64_t ldb, float beta, float* c, int64_t ldc) {
  if (m == 0 || n == 0) return;
  MOTIF_CHECK(cpu_runs_dnnl_bf16_gemm(), "oneDNN: dnnl_gemm_bf16bf16f32 is not loaded in this process or does not run on this CPU");
  check_strides("bf16_gemm_rows", trans_a, trans_b, m, n, k, lda, ldb, ldc);
  auto call = shape_of(trans_a, trans_b, m, n, k);
  call.onednn = true, call.bf16 = true;
  call.threads = openmp_threads();
  auto product = [&](int64_t rows, const uint16_t* pa, int64_t pa_ld, float* pc, int64_t pc_ld) {
    run_recorded(call, [&] {
      const int status = dnnl_bf16_gemm()(trans_a ? 'T' : 'N', trans_b ? 'T' : 'N', rows, n, k, alpha, pa, pa_ld, b,
                                          ldb, beta, pc, pc_ld);
      MOTIF_CHECK(status == 0, "oneDNN: dnnl_gemm_bf16bf16f32 failed (status {}) on [{}, {}]·[{}, {}]", status, rows,
                  k, k, n);
    });
  };
  if (batch_invariant_products()) {
    call.threads = 1;
    call.m = kInvariantRowTile;
    for_invariant_tiles(trans_a, m, n, k, a, lda, beta, c, ldc, [&](const uint16_t* ta, int64_t tlda, float* tc, int64_t tldc) {
      product(kInvariantRowTile, ta, tlda, tc, tldc);
    });
    return;
  }
  product(m, a, lda, c, ldc);
}

}  // namespace motif
