// Element-wise row kernels on float arrays for the fused softmax and SiLU·up: AVX-512 when this
// CPU has it (checked once at run time; the rest of the build targets plain x86-64), else plain
// loops with std::exp. No LibTorch here: callers split the rows over threads.
//
// The AVX-512 exp is Cephes' expf (x = n·ln2 + r with |r| <= ln2/2, e^r by a degree-5 polynomial,
// 2^n by scalef), within 2 ulp of the correctly rounded value for normal results; inputs below
// -104 give 0 (so the masked scores' exp, of the dtype's lowest, is exactly 0), +inf and NaN
// propagate. Results agree with ATen's (Sleef) to float rounding, not bit for bit.
#pragma once

#include <cstdint>

namespace motif::vec {

// True when the AVX-512 path runs (the CPU has it and ScalarOnly is not in force).
bool avx512();

// Forces the plain-loop path for a scope (tests compare both paths).
class ScalarOnly {
 public:
  ScalarOnly();
  ~ScalarOnly();
  ScalarOnly(const ScalarOnly&) = delete;
  ScalarOnly& operator=(const ScalarOnly&) = delete;

 private:
  bool previous_;
};

// y[i] = exp(x[i]), n floats (x == y allowed).
void exp(const float* x, float* y, int64_t n);

// One row's softmax in place: x[0, split) += head[0, split) and x[split, n) += tail[0, n - split)
// (a null bias adds nothing), then x = exp(x - max x) / Σ exp(x - max x).
void softmax_row(float* x, int64_t n, const float* head = nullptr, int64_t split = 0, const float* tail = nullptr);

// The softmax's backward for one row in place: dp = p·(dp − Σ dp·p) (p: the softmax's output).
void softmax_backward_row(const float* p, float* dp, int64_t n);

// h = silu(g)·u = g / (1 + exp(-g)) · u, n floats.
void silu_mul(const float* g, const float* u, float* h, int64_t n);

// The gradients of h = silu(g)·u from dh: dg = dh·u·σ(g)·(1 + g·(1 − σ(g))), du = dh·silu(g).
void silu_mul_backward(const float* dh, const float* g, const float* u, float* dg, float* du, int64_t n);

}  // namespace motif::vec
