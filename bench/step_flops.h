// Floating-point operations of one MotIF step, counted from the shapes the code actually runs
// (padded lengths, full masked score matrices except the key blocks causal_attention skips, the
// prefix's key/value-only last layer, the
// answer-only last layer of the prompts: one query row each). Only
// matrix products are counted (linears, LoRA, attention scores and values, the patch embedding);
// norms, softmax and element-wise work are left out. One multiply-add = 2 FLOPs.
//
// Backward, per product y = x·Wᵀ: dX when anything upstream trains (always, with a trainable
// projector), dW only for trainable W; LoRA gets dA, dB and its dX; attention products get both
// operand gradients. The frozen tower has no backward. With gradient checkpointing the backward
// also counts the decoder layers' recomputed forward.
#pragma once

#include <cstdint>

#include "model/config.h"

namespace motif::bench {

struct StepShape {
  int64_t images = 0;            // images through the tower
  // Plain batch: `rows` full prompts of `sequence` merged tokens each (image tokens included).
  // Shared-prefix batch: `groups` prefixes of `prefix` merged tokens (image included) and `rows`
  // continuations of `continuation` tokens.
  bool shared_prefix = false;
  int64_t rows = 0, sequence = 0;
  int64_t groups = 0, prefix = 0, continuation = 0;
  bool backward = true;          // training (false: scoring)
  int64_t lora_rank = 0;         // 0: no LoRA; else on every q,k,v,o,gate,up,down
  bool language_model_trainable = false;
  int64_t causal_blocks = 1;     // causal self-attention (the prefix; plain prompts) in this many
                                 // row blocks, each scored against the keys up to its last row
  bool recompute_layers = false;  // gradient checkpointing: backward runs every decoder layer's
                                  // forward again (model/gradient_checkpoint.h)
};

// Query-key pairs scored by causal self-attention over t positions in `blocks` row blocks
// (model/attention.h: causal_attention; 1 block: all t·t).
double causal_score_pairs(int64_t t, int64_t blocks);

struct StepFlops {
  double vision = 0;     // tower forward
  double forward = 0;    // projector + decoder + answer head
  double backward = 0;
  double total() const { return vision + forward + backward; }
};

StepFlops count_step_flops(const model::LlavaConfig& config, const StepShape& shape);

}  // namespace motif::bench
