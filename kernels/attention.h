// Attention kernels, each beside the reference it must equal (transformers 4.40's eager
// attention: scores in the activation dtype, softmax in float32), in two layouts:
//
//  * one segment: every query row attends to its own keys (optionally after a prefix that was
//    already concatenated in front) — eager_attention, the reference; block_attention, the fp32
//    kernel that scores causal row blocks only against the keys up to their last row;
//  * shared-prefix groups: rows come in G consecutive blocks of K rows; block g continues prefix
//    row g. Each row attends to its group's prefix keys and (masked) to its own segment. The
//    prefix part runs as one GEMM per group and kv head over all rep·K·T query rows of the group,
//    instead of copying the prefix keys/values once per row; the softmax spans both parts at once,
//    so the result equals eager attention over cat(prefix, own) keys.
//
// Queries must already carry the 1/sqrt(head_dim) factor (apply it to q, T×d values, rather than
// to the T×S scores). Which one runs is model/attention.h's choice (kernels/fused_or_reference.h).
#pragma once

#include <ATen/core/Tensor.h>

#include <initializer_list>

namespace motif::kernels {

// q [B, H, T, d]; k, v [B, Hkv, S, d]; mask additive, broadcastable to [B, 1, T, S], or undefined
// -> [B, T, H·d] (heads concatenated, ready for o_proj). H must be a multiple of Hkv (grouped-query
// attention repeats kv heads).
at::Tensor eager_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v, const at::Tensor& mask);

// fp32 self-attention in `blocks` row blocks as one autograd Function on raw GEMMs: q [B, H, T, d];
// k, v [B, Hkv, T, d]; mask additive [1 or B, 1, T, T] hiding every key after its query, or
// undefined with blocks == 1 (bidirectional, CLIP's tower) -> [B, T, H·d]. The masked keys'
// probabilities are exactly 0, so results equal eager_attention's to float rounding, with
// (blocks + 1) / (2·blocks) of the score FLOPs.
at::Tensor block_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v, const at::Tensor& mask,
                           int64_t blocks);

// Shared-prefix groups: q [G·K, H, T, d]; own_k, own_v [G·K, Hkv, S, d]; own_mask additive
// [G·K, 1, T, S]; prefix_k, prefix_v [G, Hkv, P, d]; prefix_bias additive [G, 1, 1, P] or undefined
// (every prefix key visible) -> [G·K, T, H·d].
// The fp32 kernel: both parts' scores written into one buffer, softmax and its backward in place.
at::Tensor grouped_prefix_attention_fused(const at::Tensor& q, const at::Tensor& own_k, const at::Tensor& own_v,
                                          const at::Tensor& own_mask, const at::Tensor& prefix_k,
                                          const at::Tensor& prefix_v, const at::Tensor& prefix_bias);
// The same in ATen ops (any dtype).
at::Tensor grouped_prefix_attention_reference(const at::Tensor& q, const at::Tensor& own_k, const at::Tensor& own_v,
                                              const at::Tensor& own_mask, const at::Tensor& prefix_k,
                                              const at::Tensor& prefix_v, const at::Tensor& prefix_bias);

// Every tensor fp32: what the raw-GEMM kernels take.
bool all_float(std::initializer_list<at::Tensor> xs);

}  // namespace motif::kernels
