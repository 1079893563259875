// Shared-prefix groups (MotIF: one trajectory image, 1 positive + 10 negative descriptions). Every
// prompt of a group shares the image and the text before the motion description; that prefix runs
// through the decoder once per group, and the continuations run as one batch whose attention sees
// their group's prefix keys/values (gradients flow back into the shared prefix). The logits equal
// those of running each full prompt alone (tests/model/shared_prefix_test.cpp).
//
//   full prompt r  =  prefix_ids[group_of_row[r]] (unpadded)  ++  continuation_ids[r] (unpadded)
//
// Usage:
//   SharedPrefixInputs in{prefix_ids, prefix_mask, pixel_values, {}, cont_ids, cont_mask, groups, pos};
//   auto logits = forward_shared_prefix(*model, in).logits;   // [R, V] at pos (continuation index)
//
// Regular groups (K consecutive rows per group, MotIF's 11) run the prefixes and continuations in
// one pass per layer (model/two_part_decoder.h); others run the prefixes first, then the
// continuations against a per-row copy of their prefix keys/values.
#pragma once

#include <ATen/core/Tensor.h>

namespace motif::model {

class LlavaImpl;

struct SharedPrefixInputs {
  at::Tensor prefix_ids;         // [G, Lp] int64, right-padded; image placeholder(s) inside
  at::Tensor prefix_mask;        // [G, Lp] (1 = token, 0 = padding)
  at::Tensor pixel_values;       // [N, 3, S, S] the prefixes' images in order, or
  at::Tensor vision_features;    // [N, P, Dv] selected tower features (frozen-tower cache)
  at::Tensor continuation_ids;   // [R, Lc] int64, right-padded, no image placeholders
  at::Tensor continuation_mask;  // [R, Lc]
  at::Tensor group_of_row;       // [R] int64 in [0, G): the prefix each continuation extends
  at::Tensor logit_positions;    // [R] int64 index in the continuation whose logits are returned
};

struct SharedPrefixOptions {
  bool checkpoint_layers = false;  // recompute each layer in backward: folded groups every layer
                                   // (prefix and continuations); per-row prefixes the
                                   // continuation layers when the prefix needs no gradient
  bool fold_groups = true;         // rows in equal consecutive blocks per group: attend to the
                                   // prefix with one GEMM per group (else copy it per row)
};

struct SharedPrefixOutput {
  at::Tensor logits;          // [R, V]
  at::Tensor prefix_lengths;  // [G] merged prefix lengths (image tokens expanded)
};

SharedPrefixOutput forward_shared_prefix(LlavaImpl& model, const SharedPrefixInputs& inputs,
                                         const SharedPrefixOptions& options = {});

}  // namespace motif::model
