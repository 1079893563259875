#include "common/vector_math.h"

#include <immintrin.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

namespace motif::vec {
namespace {

std::atomic<bool> g_scalar_only{false};

bool cpu_has_avx512() {
  static const bool has = __builtin_cpu_supports("avx512f");
  return has;
}

// ---- plain loops (any x86-64) ----

void softmax_row_scalar(float* x, int64_t n, const float* head, int64_t split, const float* tail) {
  float max = -std::numeric_limits<float>::infinity();
  for (int64_t i = 0; i < n; ++i) {
    const float* bias = i < split ? head : tail;
    if (bias != nullptr) x[i] += bias[i < split ? i : i - split];
    max = std::max(max, x[i]);
  }
  double sum = 0.0;  // one running sum: in double, or it drifts over ~700 terms
  for (int64_t i = 0; i < n; ++i) {
    x[i] = std::exp(x[i] - max);
    sum += x[i];
  }
  const float inv = 1.0f / static_cast<float>(sum);
  for (int64_t i = 0; i < n; ++i) x[i] *= inv;
}

void softmax_backward_row_scalar(const float* p, float* dp, int64_t n) {
  double dot = 0.0;
  for (int64_t i = 0; i < n; ++i) dot += static_cast<double>(dp[i]) * p[i];
  const auto total = static_cast<float>(dot);
  for (int64_t i = 0; i < n; ++i) dp[i] = p[i] * (dp[i] - total);
}

// ---- AVX-512 ----

#define MOTIF_AVX512 __attribute__((target("avx512f")))

// Lanes [0, count) of a 16-float block (count >= 16: all).
MOTIF_AVX512 inline __mmask16 lanes(int64_t count) {
  return count >= 16 ? static_cast<__mmask16>(0xFFFF) : static_cast<__mmask16>((1u << count) - 1u);
}

// Cephes expf on 16 lanes.
MOTIF_AVX512 inline __m512 exp16(__m512 x) {
  x = _mm512_max_ps(_mm512_set1_ps(-104.0f), x);  // second operand returned for NaN: NaN propagates
  const __m512 n = _mm512_roundscale_ps(_mm512_mul_ps(x, _mm512_set1_ps(1.44269504088896341f)),
                                        _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m512 r = _mm512_fnmadd_ps(n, _mm512_set1_ps(0.693359375f), x);  // x - n·ln2, ln2 in two parts
  r = _mm512_fnmadd_ps(n, _mm512_set1_ps(-2.12194440e-4f), r);
  __m512 p = _mm512_set1_ps(1.9875691500e-4f);
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(1.3981999507e-3f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(8.3334519073e-3f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(4.1665795894e-2f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(1.6666665459e-1f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(5.0000001201e-1f));
  p = _mm512_fmadd_ps(p, _mm512_mul_ps(r, r), _mm512_add_ps(r, _mm512_set1_ps(1.0f)));  // p·r² + r + 1
  return _mm512_scalef_ps(p, n);
}

MOTIF_AVX512 void exp_avx512(const float* x, float* y, int64_t n) {
  for (int64_t i = 0; i < n; i += 16) {
    const __mmask16 k = lanes(n - i);
    _mm512_mask_storeu_ps(y + i, k, exp16(_mm512_maskz_loadu_ps(k, x + i)));
  }
}

// x[from, to) += bias[0, to - from) (bias may be null); returns the running max over them.
MOTIF_AVX512 inline __m512 add_and_max(float* x, int64_t from, int64_t to, const float* bias, __m512 max) {
  for (int64_t i = from; i < to; i += 16) {
    const __mmask16 k = lanes(to - i);
    __m512 v = _mm512_maskz_loadu_ps(k, x + i);
    if (bias != nullptr) {
      v = _mm512_add_ps(v, _mm512_maskz_loadu_ps(k, bias + (i - from)));
      _mm512_mask_storeu_ps(x + i, k, v);
    }
    max = _mm512_mask_max_ps(max, k, max, v);
  }
  return max;
}

MOTIF_AVX512 void softmax_row_avx512(float* x, int64_t n, const float* head, int64_t split, const float* tail) {
  __m512 vmax = _mm512_set1_ps(-std::numeric_limits<float>::infinity());
  vmax = add_and_max(x, 0, split, head, vmax);
  vmax = add_and_max(x, split, n, tail, vmax);
  const __m512 max = _mm512_set1_ps(_mm512_reduce_max_ps(vmax));
  __m512 sum = _mm512_setzero_ps();
  for (int64_t i = 0; i < n; i += 16) {
    const __mmask16 k = lanes(n - i);
    const __m512 e = exp16(_mm512_sub_ps(_mm512_maskz_loadu_ps(k, x + i), max));
    _mm512_mask_storeu_ps(x + i, k, e);
    sum = _mm512_mask_add_ps(sum, k, sum, e);
  }
  const __m512 inv = _mm512_set1_ps(1.0f / _mm512_reduce_add_ps(sum));
  for (int64_t i = 0; i < n; i += 16) {
    const __mmask16 k = lanes(n - i);
    _mm512_mask_storeu_ps(x + i, k, _mm512_mul_ps(_mm512_maskz_loadu_ps(k, x + i), inv));
  }
}

MOTIF_AVX512 void softmax_backward_row_avx512(const float* p, float* dp, int64_t n) {
  __m512 dot = _mm512_setzero_ps();
  for (int64_t i = 0; i < n; i += 16) {
    const __mmask16 k = lanes(n - i);
    dot = _mm512_fmadd_ps(_mm512_maskz_loadu_ps(k, dp + i), _mm512_maskz_loadu_ps(k, p + i), dot);
  }
  const __m512 total = _mm512_set1_ps(_mm512_reduce_add_ps(dot));
  for (int64_t i = 0; i < n; i += 16) {
    const __mmask16 k = lanes(n - i);
    const __m512 d = _mm512_sub_ps(_mm512_maskz_loadu_ps(k, dp + i), total);
    _mm512_mask_storeu_ps(dp + i, k, _mm512_mul_ps(_mm512_maskz_loadu_ps(k, p + i), d));
  }
}

MOTIF_AVX512 void silu_mul_avx512(const float* g, const float* u, float* h, int64_t n) {
  const __m512 one = _mm512_set1_ps(1.0f);
  for (int64_t i = 0; i < n; i += 16) {
    const __mmask16 k = lanes(n - i);
    const __m512 gv = _mm512_maskz_loadu_ps(k, g + i);
    const __m512 silu = _mm512_div_ps(gv, _mm512_add_ps(one, exp16(_mm512_sub_ps(_mm512_setzero_ps(), gv))));
    _mm512_mask_storeu_ps(h + i, k, _mm512_mul_ps(silu, _mm512_maskz_loadu_ps(k, u + i)));
  }
}

MOTIF_AVX512 void silu_mul_backward_avx512(const float* dh, const float* g, const float* u, float* dg, float* du,
                                           int64_t n) {
  const __m512 one = _mm512_set1_ps(1.0f);
  for (int64_t i = 0; i < n; i += 16) {
    const __mmask16 k = lanes(n - i);
    const __m512 gv = _mm512_maskz_loadu_ps(k, g + i), dhv = _mm512_maskz_loadu_ps(k, dh + i);
    const __m512 denom = _mm512_add_ps(one, exp16(_mm512_sub_ps(_mm512_setzero_ps(), gv)));  // 1 + e^-g
    const __m512 sigmoid = _mm512_div_ps(one, denom);
    const __m512 silu = _mm512_div_ps(gv, denom);
    // dsilu = dh·u; dg = dsilu·σ·(1 + g·(1 − σ))
    const __m512 dsilu = _mm512_mul_ps(dhv, _mm512_maskz_loadu_ps(k, u + i));
    const __m512 slope = _mm512_fmadd_ps(gv, _mm512_sub_ps(one, sigmoid), one);
    _mm512_mask_storeu_ps(dg + i, k, _mm512_mul_ps(_mm512_mul_ps(dsilu, sigmoid), slope));
    _mm512_mask_storeu_ps(du + i, k, _mm512_mul_ps(dhv, silu));
  }
}

}  // namespace

bool avx512() { return cpu_has_avx512() && !g_scalar_only.load(std::memory_order_relaxed); }

ScalarOnly::ScalarOnly() : previous_(g_scalar_only.exchange(true)) {}
ScalarOnly::~ScalarOnly() { g_scalar_only.store(previous_); }

void exp(const float* x, float* y, int64_t n) {
  if (avx512()) return exp_avx512(x, y, n);
  for (int64_t i = 0; i < n; ++i) y[i] = std::exp(x[i]);
}

void softmax_row(float* x, int64_t n, const float* head, int64_t split, const float* tail) {
  split = std::clamp<int64_t>(split, 0, n);
  if (avx512()) return softmax_row_avx512(x, n, head, split, tail);
  softmax_row_scalar(x, n, head, split, tail);
}

void softmax_backward_row(const float* p, float* dp, int64_t n) {
  if (avx512()) return softmax_backward_row_avx512(p, dp, n);
  softmax_backward_row_scalar(p, dp, n);
}

void silu_mul(const float* g, const float* u, float* h, int64_t n) {
  if (avx512()) return silu_mul_avx512(g, u, h, n);
  for (int64_t i = 0; i < n; ++i) h[i] = g[i] / (1.0f + std::exp(-g[i])) * u[i];
}

void silu_mul_backward(const float* dh, const float* g, const float* u, float* dg, float* du, int64_t n) {
  if (avx512()) return silu_mul_backward_avx512(dh, g, u, dg, du, n);
  for (int64_t i = 0; i < n; ++i) {
    const float denom = 1.0f + std::exp(-g[i]);
    const float sigmoid = 1.0f / denom;
    dg[i] = dh[i] * u[i] * sigmoid * (1.0f + g[i] * (1.0f - sigmoid));
    du[i] = dh[i] * (g[i] / denom);
  }
}

}  // namespace motif::vec
