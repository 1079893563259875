#include "kernels/vector_math.h"

#include <immintrin.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>

namespace motif::vec {
namespace {

std::atomic<int> g_cap{static_cast<int>(Isa::avx512)};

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

// Cephes expf's constants, shared by the vector paths: x = n·ln2 + r with n = round(x·log2 e),
// ln2 in two parts (the first exact in a few bits, so n·ln2_hi is exact), e^r ≈ 1 + r + r²·P(r).
namespace cephes {
constexpr float log2e = 1.44269504088896341f;
constexpr float ln2_hi = 0.693359375f, ln2_lo = -2.12194440e-4f;
constexpr float poly[6] = {1.9875691500e-4f, 1.3981999507e-3f, 8.3334519073e-3f,
                           4.1665795894e-2f, 1.6666665459e-1f, 5.0000001201e-1f};  // P's, highest first
constexpr float lowest_input = -104.0f;  // e^x below it rounds to 0 (2^-150 and less)
}  // namespace cephes

// ---- AVX-512 ----

#define MOTIF_AVX512 __attribute__((target("avx512f")))

// Lanes [0, count) of a 16-float block (count >= 16: all).
MOTIF_AVX512 inline __mmask16 lanes(int64_t count) {
  return count >= 16 ? static_cast<__mmask16>(0xFFFF) : static_cast<__mmask16>((1u << count) - 1u);
}

// Cephes expf on 16 lanes.
MOTIF_AVX512 inline __m512 exp16(__m512 x) {
  x = _mm512_max_ps(_mm512_set1_ps(cephes::lowest_input), x);  // second operand returned for NaN: NaN propagates
  const __m512 n = _mm512_roundscale_ps(_mm512_mul_ps(x, _mm512_set1_ps(cephes::log2e)),
                                        _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m512 r = _mm512_fnmadd_ps(n, _mm512_set1_ps(cephes::ln2_hi), x);  // x - n·ln2, ln2 in two parts
  r = _mm512_fnmadd_ps(n, _mm512_set1_ps(cephes::ln2_lo), r);
  __m512 p = _mm512_set1_ps(cephes::poly[0]);
  for (int i = 1; i < 6; ++i) p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(cephes::poly[i]));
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

// ---- AVX2 + FMA ----

#define MOTIF_AVX2 __attribute__((target("avx2,fma")))

// An 8-float block at p with `count` valid lanes (count >= 8: all). Full blocks use plain loads
// and stores; only a row's tail is masked — and its store goes through a buffer, since AMD's
// masked stores (vmaskmovps) are microcoded and slow.
MOTIF_AVX2 inline __m256i lanes8(int64_t count) {
  const __m256i index = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  return _mm256_cmpgt_epi32(_mm256_set1_epi32(static_cast<int>(std::min<int64_t>(count, 8))), index);
}
MOTIF_AVX2 inline __m256 load8(const float* p, int64_t count) {  // invalid lanes 0
  return count >= 8 ? _mm256_loadu_ps(p) : _mm256_maskload_ps(p, lanes8(count));
}
MOTIF_AVX2 inline void store8(float* p, int64_t count, __m256 v) {
  if (count >= 8) return _mm256_storeu_ps(p, v);
  alignas(32) float buffer[8];
  _mm256_store_ps(buffer, v);
  std::memcpy(p, buffer, static_cast<size_t>(count) * sizeof(float));
}
// v in the valid lanes, `otherwise` in the rest.
MOTIF_AVX2 inline __m256 keep8(int64_t count, __m256 v, __m256 otherwise) {
  return count >= 8 ? v : _mm256_blendv_ps(otherwise, v, _mm256_castsi256_ps(lanes8(count)));
}

// 2^e for integer e in [-126, 127], built in the exponent field.
MOTIF_AVX2 inline __m256 pow2(__m256i e) {
  return _mm256_castsi256_ps(_mm256_slli_epi32(_mm256_add_epi32(e, _mm256_set1_epi32(127)), 23));
}

// Cephes expf on 8 lanes: the AVX-512 exp16's steps, with p·2^n as (p·2^⌊n/2⌋)·2^(n−⌊n/2⌋) — both
// factors normal for n in [-150, 128], and the first product exact, so the result rounds once.
MOTIF_AVX2 inline __m256 exp8(__m256 x) {
  x = _mm256_max_ps(_mm256_set1_ps(cephes::lowest_input), x);  // second operand returned for NaN: NaN propagates
  x = _mm256_min_ps(_mm256_set1_ps(89.0f), x);    // e^89 overflows: n stays <= 128
  const __m256 n = _mm256_round_ps(_mm256_mul_ps(x, _mm256_set1_ps(cephes::log2e)),
                                   _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m256 r = _mm256_fnmadd_ps(n, _mm256_set1_ps(cephes::ln2_hi), x);  // x - n·ln2, ln2 in two parts
  r = _mm256_fnmadd_ps(n, _mm256_set1_ps(cephes::ln2_lo), r);
  __m256 p = _mm256_set1_ps(cephes::poly[0]);
  for (int i = 1; i < 6; ++i) p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(cephes::poly[i]));
  p = _mm256_fmadd_ps(p, _mm256_mul_ps(r, r), _mm256_add_ps(r, _mm256_set1_ps(1.0f)));  // p·r² + r + 1
  const __m256i e = _mm256_cvtps_epi32(n), half = _mm256_srai_epi32(e, 1);
  return _mm256_mul_ps(_mm256_mul_ps(p, pow2(half)), pow2(_mm256_sub_epi32(e, half)));
}

MOTIF_AVX2 inline float reduce_max8(__m256 v) {
  __m128 m = _mm_max_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  m = _mm_max_ps(m, _mm_movehl_ps(m, m));
  m = _mm_max_ss(m, _mm_movehdup_ps(m));
  return _mm_cvtss_f32(m);
}
MOTIF_AVX2 inline float reduce_add8(__m256 v) {
  __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  s = _mm_add_ps(s, _mm_movehl_ps(s, s));
  s = _mm_add_ss(s, _mm_movehdup_ps(s));
  return _mm_cvtss_f32(s);
}

MOTIF_AVX2 void exp_avx2(const float* x, float* y, int64_t n) {
  for (int64_t i = 0; i < n; i += 8) {
    const int64_t k = n - i;
    store8(y + i, k, exp8(load8(x + i, k)));
  }
}

// x[from, to) += bias[0, to - from) (bias may be null); returns the running max over them.
MOTIF_AVX2 inline __m256 add_and_max8(float* x, int64_t from, int64_t to, const float* bias, __m256 max) {
  for (int64_t i = from; i < to; i += 8) {
    const int64_t k = to - i;
    __m256 v = load8(x + i, k);
    if (bias != nullptr) {
      v = _mm256_add_ps(v, load8(bias + (i - from), k));
      store8(x + i, k, v);
    }
    max = _mm256_max_ps(max, keep8(k, v, max));
  }
  return max;
}

MOTIF_AVX2 void softmax_row_avx2(float* x, int64_t n, const float* head, int64_t split, const float* tail) {
  __m256 vmax = _mm256_set1_ps(-std::numeric_limits<float>::infinity());
  vmax = add_and_max8(x, 0, split, head, vmax);
  vmax = add_and_max8(x, split, n, tail, vmax);
  const __m256 max = _mm256_set1_ps(reduce_max8(vmax));
  __m256 sum = _mm256_setzero_ps();
  for (int64_t i = 0; i < n; i += 8) {
    const int64_t k = n - i;
    const __m256 e = exp8(_mm256_sub_ps(load8(x + i, k), max));
    store8(x + i, k, e);
    sum = _mm256_add_ps(sum, keep8(k, e, _mm256_setzero_ps()));
  }
  const __m256 inv = _mm256_set1_ps(1.0f / reduce_add8(sum));
  for (int64_t i = 0; i < n; i += 8) {
    const int64_t k = n - i;
    store8(x + i, k, _mm256_mul_ps(load8(x + i, k), inv));
  }
}

MOTIF_AVX2 void softmax_backward_row_avx2(const float* p, float* dp, int64_t n) {
  __m256 dot = _mm256_setzero_ps();
  for (int64_t i = 0; i < n; i += 8) {
    const int64_t k = n - i;  // invalid lanes load as 0
    dot = _mm256_fmadd_ps(load8(dp + i, k), load8(p + i, k), dot);
  }
  const __m256 total = _mm256_set1_ps(reduce_add8(dot));
  for (int64_t i = 0; i < n; i += 8) {
    const int64_t k = n - i;
    store8(dp + i, k, _mm256_mul_ps(load8(p + i, k), _mm256_sub_ps(load8(dp + i, k), total)));
  }
}

MOTIF_AVX2 void silu_mul_avx2(const float* g, const float* u, float* h, int64_t n) {
  const __m256 one = _mm256_set1_ps(1.0f);
  for (int64_t i = 0; i < n; i += 8) {
    const int64_t k = n - i;
    const __m256 gv = load8(g + i, k);
    const __m256 silu = _mm256_div_ps(gv, _mm256_add_ps(one, exp8(_mm256_sub_ps(_mm256_setzero_ps(), gv))));
    store8(h + i, k, _mm256_mul_ps(silu, load8(u + i, k)));
  }
}

MOTIF_AVX2 void silu_mul_backward_avx2(const float* dh, const float* g, const float* u, float* dg, float* du,
                                       int64_t n) {
  const __m256 one = _mm256_set1_ps(1.0f);
  for (int64_t i = 0; i < n; i += 8) {
    const int64_t k = n - i;
    const __m256 gv = load8(g + i, k), dhv = load8(dh + i, k);
    const __m256 denom = _mm256_add_ps(one, exp8(_mm256_sub_ps(_mm256_setzero_ps(), gv)));  // 1 + e^-g
    const __m256 sigmoid = _mm256_div_ps(one, denom);
    const __m256 silu = _mm256_div_ps(gv, denom);
    const __m256 dsilu = _mm256_mul_ps(dhv, load8(u + i, k));
    const __m256 slope = _mm256_fmadd_ps(gv, _mm256_sub_ps(one, sigmoid), one);
    store8(dg + i, k, _mm256_mul_ps(_mm256_mul_ps(dsilu, sigmoid), slope));
    store8(du + i, k, _mm256_mul_ps(dhv, silu));
  }
}

}  // namespace

const char* isa_name(Isa isa) {
  switch (isa) {
    case Isa::avx512: return "avx512";
    case Isa::avx2: return "avx2";
    case Isa::plain: break;
  }
  return "plain";
}

Isa cpu_isa() {
  static const Isa best = __builtin_cpu_supports("avx512f")                                        ? Isa::avx512
                          : __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") ? Isa::avx2
                                                                                            : Isa::plain;
  return best;
}

Isa isa() { return static_cast<Isa>(std::min(static_cast<int>(cpu_isa()), g_cap.load(std::memory_order_relaxed))); }

ScopedIsaCap::ScopedIsaCap(Isa most) : previous_(g_cap.exchange(static_cast<int>(most))) {}
ScopedIsaCap::~ScopedIsaCap() { g_cap.store(previous_); }

void exp(const float* x, float* y, int64_t n) {
  switch (isa()) {
    case Isa::avx512: return exp_avx512(x, y, n);
    case Isa::avx2: return exp_avx2(x, y, n);
    case Isa::plain: break;
  }
  for (int64_t i = 0; i < n; ++i) y[i] = std::exp(x[i]);
}

void softmax_row(float* x, int64_t n, const float* head, int64_t split, const float* tail) {
  split = std::clamp<int64_t>(split, 0, n);
  switch (isa()) {
    case Isa::avx512: return softmax_row_avx512(x, n, head, split, tail);
    case Isa::avx2: return softmax_row_avx2(x, n, head, split, tail);
    case Isa::plain: break;
  }
  softmax_row_scalar(x, n, head, split, tail);
}

void softmax_backward_row(const float* p, float* dp, int64_t n) {
  switch (isa()) {
    case Isa::avx512: return softmax_backward_row_avx512(p, dp, n);
    case Isa::avx2: return softmax_backward_row_avx2(p, dp, n);
    case Isa::plain: break;
  }
  softmax_backward_row_scalar(p, dp, n);
}

void silu_mul(const float* g, const float* u, float* h, int64_t n) {
  switch (isa()) {
    case Isa::avx512: return silu_mul_avx512(g, u, h, n);
    case Isa::avx2: return silu_mul_avx2(g, u, h, n);
    case Isa::plain: break;
  }
  for (int64_t i = 0; i < n; ++i) h[i] = g[i] / (1.0f + std::exp(-g[i])) * u[i];
}

void silu_mul_backward(const float* dh, const float* g, const float* u, float* dg, float* du, int64_t n) {
  switch (isa()) {
    case Isa::avx512: return silu_mul_backward_avx512(dh, g, u, dg, du, n);
    case Isa::avx2: return silu_mul_backward_avx2(dh, g, u, dg, du, n);
    case Isa::plain: break;
  }
  for (int64_t i = 0; i < n; ++i) {
    const float denom = 1.0f + std::exp(-g[i]);
    const float sigmoid = 1.0f / denom;
    dg[i] = dh[i] * u[i] * sigmoid * (1.0f + g[i] * (1.0f - sigmoid));
    du[i] = dh[i] * (g[i] / denom);
  }
}

}  // namespace motif::vec
