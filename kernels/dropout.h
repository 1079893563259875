// Dropout whose mask is a pure function of a key and the element's index (counter-based, as
// Philox is for CUDA): element i of the flattened input is kept iff
//     bits(i) = mix32(mix32(i ⊕ key.lo) ⊕ key.hi),   (bits(i) >> 8) ≥ ⌈p · 2²⁴⌉,
// i.e. a 24-bit uniform u(i) ≥ p, and a kept element is scaled by 1/(1−p) (as at::dropout);
// mix32 is Wellons' "lowbias32" integer hash. One key is drawn from ATen's default CPU generator
// per call (one random64), so seeding and the saved generator state reproduce every mask — for
// resume, and for gradient checkpointing's recompute (model/gradient_checkpoint.h restores the
// generator state, as torch.utils.checkpoint's preserve_rng_state does). The backward pass
// regenerates the mask from the key instead of storing it.
//
// The mask depends on nothing else: not the thread count, not the instruction set (AVX-512, AVX2
// and plain loops give the same bits), not the chunking. It replaces at::dropout's per-element
// Bernoulli draws from one mt19937 stream, which ran serially (23.5% of a 7B training step).
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>

namespace motif::kernels {

struct DropoutKey {
  uint32_t lo = 0, hi = 0;
};

// One key from ATen's default CPU generator (under its mutex).
DropoutKey draw_dropout_key();

// The mask's threshold for probability p in [0, 1): ⌈p · 2²⁴⌉.
uint32_t dropout_threshold(double p);

// y[i] = x[i] / (1 − p) where element first + i is kept, else 0; n floats (x == y allowed).
void dropout_span(const float* x, float* y, int64_t n, uint32_t first, DropoutKey key, double p);

// The autograd-aware op: x any shape (fp32; other dtypes are cast to fp32 first) -> fp32, same
// shape. p = 0 returns x (cast). Throws when x has 2³² elements or more (the counter is 32 bits).
at::Tensor counter_dropout(const at::Tensor& x, double p, DropoutKey key);

}  // namespace motif::kernels
