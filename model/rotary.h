// Rotary position embedding, HF rotate_half convention (spec §3.3): dimension pairs (j, j+d/2),
// inv_freq[i] = 1 / theta^(2i/d) in float32, emb = cat(freqs, freqs), q' = q·cos + rotate_half(q)·sin.
// HF checkpoints already carry the permuted q/k rows this convention needs.
#pragma once

#include <ATen/core/Tensor.h>

#include <utility>

namespace motif::model {

// position_ids [B, T] (int64) -> (cos, sin), each [B, T, head_dim] float32.
std::pair<at::Tensor, at::Tensor> rope_cos_sin(const at::Tensor& position_ids, int64_t head_dim,
                                               double theta);

// x [B, H, T, head_dim]; cos/sin [B, T, head_dim] (cast to x's dtype). The reference formula.
at::Tensor apply_rope(const at::Tensor& x, const at::Tensor& cos, const at::Tensor& sin);

// The same rotation, times `scale` (the attention's 1/sqrt(d) for queries, 1 for keys), on the
// projection's own layout: x [B, T, H, head_dim] -> [B, T, H, head_dim]. One pass forward and one
// backward instead of ATen's neg/cat/mul/mul/add and their backward; the float operations are those
// of apply_rope(...) * scale in the same order, so the results are bit-identical (fp32; other
// dtypes take the reference formula).
at::Tensor rope_rows(const at::Tensor& x, const at::Tensor& cos, const at::Tensor& sin, double scale);

}  // namespace motif::model
