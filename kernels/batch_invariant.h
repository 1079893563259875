// Batch-invariant products: a row's result depends on its own inputs and the weights only — not on
// how many other rows share the product, where it sits among them, or the thread count.
//
// Why a mode: oneDNN (and OpenBLAS) choose their kernel and blocking by the row count and the
// thread count, so the same row multiplied beside other rows rounds differently in the last bits.
// Measured on dnnl_sgemm ([m, 4096]·[4096, 4096]ᵀ, AVX-512): m = 1, 2-15 and ≥ 16 are three
// different kernels, and on 2 threads m ≥ 600 a fourth; on the AVX2 kernels one thread changes
// at m ≥ 300; a fixed shape on 1 vs 2 threads differs too. So a request scored beside another one
// (motif serve --batch-rows, a larger eval batch) would not give motif score's bits alone.
//
// The mode issues every gemm_rows / bf16_gemm_rows product as tiles of exactly kInvariantRowTile
// rows — the rows copied into a tile buffer (the last tile zero-padded), each tile one call on one
// thread, the tiles spread over the threads. Every call then has the same shape, strides and
// thread count whatever the batch, and a GEMM gives each row of a fixed-shape call the same
// arithmetic (checked at several offsets, for fp32 and bf16, in tests/kernels/batch_invariant_test.cpp —
// also under ONEDNN_MAX_CPU_ISA=AVX2, the kernels of a CPU without AVX-512). The price is
// the padding of the last tile, a copy of the activations, and the weights packed once per tile
// instead of once per product: docs/performance.md#batch-invariant-products has the measurement.
//
// Products that do not go through gemm_rows (at::mm fallbacks with the onednn_gemm kernel off,
// other dtypes) are not covered.
#pragma once

#include <ATen/Parallel.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

#include "kernels/blas_threads.h"

namespace motif {

// 96 = a multiple of the kernels' row blocks on both ISAs (16, 24, 32, 48): a tile of 128 rows
// puts its last rows in the AVX2 kernel's edge block, which rounds them differently.
inline constexpr int64_t kInvariantRowTile = 96;

// The mode is on (process-wide: the detector commands set it from --batch-invariant; tests and
// the bench through the scope below).
bool batch_invariant_products();
void set_batch_invariant_products(bool on);

// While alive, the products are batch-invariant (or not, with on = false); the previous mode
// is restored after.
class ScopedBatchInvariantProducts {
 public:
  explicit ScopedBatchInvariantProducts(bool on = true);
  ~ScopedBatchInvariantProducts();
  ScopedBatchInvariantProducts(const ScopedBatchInvariantProducts&) = delete;
  ScopedBatchInvariantProducts& operator=(const ScopedBatchInvariantProducts&) = delete;

 private:
  bool previous_;
};

// c [m, n] = alpha · op(a) [m, k] · b + beta · c as tiles: product(tile_a, tile_lda, tile_c, n) runs
// one kInvariantRowTile-row product of op(tile_a) (stored as op(a) is: [T, k] rows, or [k, T] when
// trans_a) into tile_c [T, n] (row stride n; holding c's rows when beta != 0). Called on ATen's
// threads, one OpenMP thread each (oneDNN follows it); OpenBLAS is set to one thread meanwhile.
template <typename T, typename Product>
void for_invariant_tiles(bool trans_a, int64_t m, int64_t n, int64_t k, const T* a, int64_t lda, float beta, float* c,
                         int64_t ldc, Product&& product) {
  constexpr int64_t rows = kInvariantRowTile;
  const int64_t tiles = (m + rows - 1) / rows;
  BlasThreads blas(1);  // OpenBLAS's count is global: set once, outside the workers
  at::parallel_for(0, tiles, 1, [&](int64_t begin, int64_t end) {
    OpenMpThreads one(1);
    thread_local std::vector<T> tile_a;
    thread_local std::vector<float> tile_c;
    tile_a.resize(static_cast<size_t>(rows * k));
    tile_c.resize(static_cast<size_t>(rows * n));
    for (int64_t t = begin; t < end; ++t) {
      const int64_t first = t * rows, used = std::min(rows, m - first);
      if (used < rows) std::fill(tile_a.begin(), tile_a.end(), T{});
      for (int64_t i = 0; i < used; ++i) {
        if (trans_a) {
          for (int64_t j = 0; j < k; ++j) tile_a[static_cast<size_t>(j * rows + i)] = a[j * lda + first + i];
        } else {
          std::memcpy(tile_a.data() + i * k, a + (first + i) * lda, sizeof(T) * static_cast<size_t>(k));
        }
      }
      if (beta != 0.0f) {  // c's rows in, the padding rows zero
        for (int64_t i = 0; i < used; ++i) std::memcpy(tile_c.data() + i * n, c + (first + i) * ldc, sizeof(float) * n);
        std::fill(tile_c.begin() + used * n, tile_c.end(), 0.0f);
      }
      product(tile_a.data(), trans_a ? rows : k, tile_c.data(), n);
      for (int64_t i = 0; i < used; ++i) std::memcpy(c + (first + i) * ldc, tile_c.data() + i * n, sizeof(float) * n);
    }
  });
}

}  // namespace motif
