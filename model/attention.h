// Eager scaled-dot-product attention as transformers 4.40 computes it (scores in the activation
// dtype, softmax in float32), in two layouts:
//
//  * eager_attention: every query row attends to its own keys (optionally after a prefix that was
//    already concatenated in front).
//  * grouped_prefix_attention: shared-prefix groups. Rows come in G consecutive blocks of K rows;
//    block g continues prefix row g. Each row attends to its group's prefix keys and (masked) to
//    its own segment. The prefix part runs as one GEMM per group and head over all K·T query rows
//    of the group, instead of copying the prefix keys/values once per row; the softmax spans both
//    parts at once, so the result equals eager attention over cat(prefix, own) keys.
//
// Queries must already carry the 1/sqrt(head_dim) factor (apply it to q, T×d values, rather than
// to the T×S scores).
#pragma once

#include <ATen/core/Tensor.h>

namespace motif::model {

// q [B, H, T, d]; k, v [B, Hkv, S, d]; mask additive, broadcastable to [B, 1, T, S], or undefined
// -> [B, T, H·d] (heads concatenated, ready for o_proj). H must be a multiple of Hkv (grouped-query attention repeats kv heads).
at::Tensor eager_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v, const at::Tensor& mask);

// Self-attention under a causal mask: q [B, H, T, d]; k, v [B, Hkv, T, d]; mask additive
// [1 or B, 1, T, T] hiding every key after its query (causal_mask with no prefix; key padding on
// top is fine) -> [B, T, H·d]. fp32 with the fused kernels: queries in `blocks` row blocks, each
// scored only against the keys up to its last row (the rest are masked, probability exactly 0).
// Otherwise, or with blocks <= 1: eager_attention.
at::Tensor causal_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v, const at::Tensor& mask,
                            int64_t blocks);
// Bidirectional attention without a mask (CLIP's tower): q [B, H, T, d]; k, v [B, Hkv, T, d] ->
// [B, T, H·d]. fp32 with the fused kernels: the causal kernel's autograd Function on raw GEMMs with
// one block and no mask; otherwise eager_attention.
at::Tensor full_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v);
// The row blocks worth it for T queries: T / 128, 1 to 8 (none below 256 positions).
int64_t causal_blocks(int64_t seq_len);

// q [G·K, H, T, d]; own_k, own_v [G·K, Hkv, S, d]; own_mask additive [G·K, 1, T, S];
// prefix_k, prefix_v [G, Hkv, P, d]; prefix_bias additive [G, 1, 1, P] or undefined (every prefix
// key visible) -> [G·K, T, H·d].
at::Tensor grouped_prefix_attention(const at::Tensor& q, const at::Tensor& own_k, const at::Tensor& own_v,
                                    const at::Tensor& own_mask, const at::Tensor& prefix_k,
                                    const at::Tensor& prefix_v, const at::Tensor& prefix_bias);

}  // namespace motif::model
