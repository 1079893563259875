// Element-wise row kernels on float arrays for the fused softmax and SiLU·up: AVX-512 when this
// CPU has it, else AVX2 + FMA (e.g. AMD EPYC Zen 2), else plain loops with std::exp — checked once
// at run time; the rest of the build targets plain x86-64. No LibTorch here: callers split the
// rows over threads.
//
// The vector exp is Cephes' expf (x = n·ln2 + r with |r| <= ln2/2, e^r by a degree-5 polynomial,
// then ·2^n: scalef on AVX-512, two exponent-field multiplies on AVX2 so that results below
// FLT_MIN round once, as scalef's do), within 2 ulp of the correctly rounded value for normal
// results; inputs below -104 give 0 (so the masked scores' exp, of the dtype's lowest, is exactly
// 0), +inf and NaN propagate. Results agree with ATen's (Sleef) to float rounding, not bit for bit.
#pragma once

#include <cstdint>

namespace motif::vec {

// The instruction sets the kernels have a path for, in order.
enum class Isa { plain, avx2, avx512 };
const char* isa_name(Isa isa);
// The best this CPU runs.
Isa cpu_isa();
// The path that runs: cpu_isa(), capped by a ScopedIsaCap in force.
Isa isa();

// Caps the path for a scope at `most` (tests run every path the CPU has).
class ScopedIsaCap {
 public:
  explicit ScopedIsaCap(Isa most);
  ~ScopedIsaCap();
  ScopedIsaCap(const ScopedIsaCap&) = delete;
  ScopedIsaCap& operator=(const ScopedIsaCap&) = delete;

 private:
  int previous_;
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
