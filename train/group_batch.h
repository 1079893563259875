// MotIF groups as shared-prefix batches (model/shared_prefix.h). A group is one image with its
// prompts (1 positive + negatives, same task). Each prompt is tokenized in full exactly as the
// unshared BatchBuilder does; the group's prefix is the longest common prefix of those token ids
// (system prompt, image, question up to the motion description), so the tokens are identical to
// the unshared batch and nothing is re-tokenized at the split. Continuations stop at the "▁" whose
// logits predict the digit (causal attention: the digit and "</s>" after it change nothing there).
//
// Usage:
//   GroupBatch b = build_group_batch(builder, {group_a_examples, group_b_examples});
//   auto logits = model::forward_shared_prefix(*model, b.inputs).logits;   // [R, V]
#pragma once

#include <vector>

#include "model/shared_prefix.h"
#include "train/batch.h"

namespace motif::train {

struct GroupBatch {
  model::SharedPrefixInputs inputs;   // logit_positions = each continuation's answer position
  at::Tensor answer_labels;           // [R] 0/1
  std::vector<const Example*> examples;  // R, row order (group by group)
  int64_t prefix_tokens = 0;          // text tokens in the prefixes (image placeholders excluded)
  int64_t continuation_tokens = 0;    // real tokens in the continuations
};

// Every group must be non-empty and hold one demo (image) and task; throws DataError naming the
// demos otherwise. The image of a group is its first example's.
GroupBatch build_group_batch(const BatchBuilder& builder, const std::vector<std::vector<Example>>& groups);

// What decides a group's padded shapes in a forward pass: its prefix's tokens (the image
// placeholder counted once), its longest continuation and its prompts. Groups of one shape run
// beside each other with exactly the shapes each has alone. Tokenizes only (no image work).
struct GroupShape {
  int64_t prefix_tokens = 0, continuation_tokens = 0, rows = 0;
  bool operator==(const GroupShape& o) const {
    return prefix_tokens == o.prefix_tokens && continuation_tokens == o.continuation_tokens && rows == o.rows;
  }
};
GroupShape group_shape(const BatchBuilder& builder, const std::vector<Example>& group);

// The same examples in groups of consecutive examples with the same demo id (shard order keeps a
// demo's pairs together).
std::vector<std::vector<Example>> group_by_demo(std::vector<Example> examples);

}  // namespace motif::train
