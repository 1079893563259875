#include "kernels/dropout.h"

#include <immintrin.h>

#include <cmath>
#include <limits>
#include <mutex>

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include "common/error.h"
#include "kernels/vector_math.h"

namespace motif::kernels {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

constexpr uint32_t kMix1 = 0x7feb352dU, kMix2 = 0x846ca68bU;
constexpr int64_t kDropoutGrain = 1 << 16;  // elements per parallel task

float keep_scale(double p) { return 1.0f / static_cast<float>(1.0 - p); }

// ---- plain loops ----

inline uint32_t mix32(uint32_t x) {
  x ^= x >> 16;
  x *= kMix1;
  x ^= x >> 15;
  x *= kMix2;
  x ^= x >> 16;
  return x;
}

inline bool kept(uint32_t index, DropoutKey key, uint32_t threshold) {
  return (mix32(mix32(index ^ key.lo) ^ key.hi) >> 8) >= threshold;
}

void dropout_plain(const float* x, float* y, int64_t n, uint32_t first, DropoutKey key, uint32_t threshold,
                   float scale) {
  for (int64_t i = 0; i < n; ++i) y[i] = kept(first + static_cast<uint32_t>(i), key, threshold) ? x[i] * scale : 0.0f;
}

// ---- AVX-512 ----

#define MOTIF_AVX512 __attribute__((target("avx512f")))

// GCC 12's _mm512_srli_epi32 passes _mm512_undefined_epi32() (`__m512i __Y = __Y;`) as its unused
// merge source, which -Wmaybe-uninitialized reports once inlined; nothing here reads it.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

MOTIF_AVX512 inline __m512i mix32_16(__m512i x) {
  x = _mm512_xor_si512(x, _mm512_srli_epi32(x, 16));
  x = _mm512_mullo_epi32(x, _mm512_set1_epi32(static_cast<int>(kMix1)));
  x = _mm512_xor_si512(x, _mm512_srli_epi32(x, 15));
  x = _mm512_mullo_epi32(x, _mm512_set1_epi32(static_cast<int>(kMix2)));
  return _mm512_xor_si512(x, _mm512_srli_epi32(x, 16));
}

MOTIF_AVX512 void dropout_avx512(const float* x, float* y, int64_t n, uint32_t first, DropoutKey key,
                                 uint32_t threshold, float scale) {
  const __m512i lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m512i lo = _mm512_set1_epi32(static_cast<int>(key.lo)), hi = _mm512_set1_epi32(static_cast<int>(key.hi));
  const __m512i thr = _mm512_set1_epi32(static_cast<int>(threshold));
  const __m512 s = _mm512_set1_ps(scale);
  for (int64_t i = 0; i < n; i += 16) {
    const int64_t left = n - i;
    const __mmask16 m = left >= 16 ? static_cast<__mmask16>(0xFFFF) : static_cast<__mmask16>((1u << left) - 1u);
    const __m512i index = _mm512_add_epi32(_mm512_set1_epi32(static_cast<int>(first + static_cast<uint32_t>(i))), lane);
    const __m512i bits = mix32_16(_mm512_xor_si512(mix32_16(_mm512_xor_si512(index, lo)), hi));
    const __mmask16 keep = _mm512_cmpge_epu32_mask(_mm512_srli_epi32(bits, 8), thr);
    const __m512 v = _mm512_maskz_loadu_ps(m, x + i);
    _mm512_mask_storeu_ps(y + i, m, _mm512_maskz_mul_ps(keep, v, s));
  }
}

#pragma GCC diagnostic pop

// ---- AVX2 ----

#define MOTIF_AVX2 __attribute__((target("avx2")))

MOTIF_AVX2 inline __m256i mix32_8(__m256i x) {
  x = _mm256_xor_si256(x, _mm256_srli_epi32(x, 16));
  x = _mm256_mullo_epi32(x, _mm256_set1_epi32(static_cast<int>(kMix1)));
  x = _mm256_xor_si256(x, _mm256_srli_epi32(x, 15));
  x = _mm256_mullo_epi32(x, _mm256_set1_epi32(static_cast<int>(kMix2)));
  return _mm256_xor_si256(x, _mm256_srli_epi32(x, 16));
}

MOTIF_AVX2 void dropout_avx2(const float* x, float* y, int64_t n, uint32_t first, DropoutKey key, uint32_t threshold,
                             float scale) {
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256i lo = _mm256_set1_epi32(static_cast<int>(key.lo)), hi = _mm256_set1_epi32(static_cast<int>(key.hi));
  // bits >> 8 < 2²⁴, so the signed compare bits >> 8 > threshold − 1 is the unsigned ≥ (threshold ≤ 2²⁴).
  const __m256i below = _mm256_set1_epi32(static_cast<int>(threshold) - 1);
  const __m256 s = _mm256_set1_ps(scale);
  int64_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const __m256i index = _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(first + static_cast<uint32_t>(i))), lane);
    const __m256i bits = mix32_8(_mm256_xor_si256(mix32_8(_mm256_xor_si256(index, lo)), hi));
    const __m256 keep = _mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_srli_epi32(bits, 8), below));
    _mm256_storeu_ps(y + i, _mm256_and_ps(keep, _mm256_mul_ps(_mm256_loadu_ps(x + i), s)));
  }
  dropout_plain(x + i, y + i, n - i, first + static_cast<uint32_t>(i), key, threshold, scale);
}

void dropout_any(const float* x, float* y, int64_t n, uint32_t first, DropoutKey key, double p) {
  const uint32_t threshold = dropout_threshold(p);
  const float scale = keep_scale(p);
  switch (vec::isa()) {
    case vec::Isa::avx512: return dropout_avx512(x, y, n, first, key, threshold, scale);
    case vec::Isa::avx2: return dropout_avx2(x, y, n, first, key, threshold, scale);
    case vec::Isa::plain: break;
  }
  dropout_plain(x, y, n, first, key, threshold, scale);
}

// y = x·mask/(1−p) over a whole contiguous tensor, split over ATen's threads.
at::Tensor apply_mask(const at::Tensor& x, double p, DropoutKey key) {
  auto in = x.contiguous();
  auto out = at::empty_like(in);
  const float* src = in.data_ptr<float>();
  float* dst = out.data_ptr<float>();
  at::parallel_for(0, in.numel(), kDropoutGrain, [&](int64_t begin, int64_t end) {
    dropout_any(src + begin, dst + begin, end - begin, static_cast<uint32_t>(begin), key, p);
  });
  return out;
}

struct CounterDropoutFunction : public torch::autograd::Function<CounterDropoutFunction> {
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& x, double p, int64_t lo, int64_t hi) {
    const DropoutKey key{static_cast<uint32_t>(lo), static_cast<uint32_t>(hi)};
    ctx->saved_data["p"] = p;
    ctx->saved_data["lo"] = lo;
    ctx->saved_data["hi"] = hi;
    return apply_mask(x, p, key);
  }
  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const DropoutKey key{static_cast<uint32_t>(ctx->saved_data["lo"].toInt()),
                         static_cast<uint32_t>(ctx->saved_data["hi"].toInt())};
    return {apply_mask(grads[0], ctx->saved_data["p"].toDouble(), key), at::Tensor(), at::Tensor(), at::Tensor()};
  }
};

}  // namespace

DropoutKey draw_dropout_key() {
  auto generator = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(generator.mutex());
  const uint64_t r = at::check_generator<at::CPUGeneratorImpl>(generator)->random64();
  return DropoutKey{static_cast<uint32_t>(r), static_cast<uint32_t>(r >> 32)};
}

uint32_t dropout_threshold(double p) {
  MOTIF_CHECK(p >= 0.0 && p < 1.0, "dropout probability {} is outside [0, 1)", p);
  return static_cast<uint32_t>(std::ceil(p * 16777216.0));
}

void dropout_span(const float* x, float* y, int64_t n, uint32_t first, DropoutKey key, double p) {
  dropout_any(x, y, n, first, key, p);
}

at::Tensor counter_dropout(const at::Tensor& x, double p, DropoutKey key) {
  dropout_threshold(p);  // checks p
  auto in = x.scalar_type() == at::kFloat ? x : x.to(at::kFloat);
  if (p == 0.0) return in;
  MOTIF_CHECK(in.numel() < (int64_t{1} << 32), "dropout over {} elements: the mask's counter is 32 bits",
              in.numel());
  return CounterDropoutFunction::apply(in, p, static_cast<int64_t>(key.lo), static_cast<int64_t>(key.hi));
}

}  // namespace motif::kernels
