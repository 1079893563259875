// The success detector's read-out, as MotIF's model_vqa_probs.py does it: at the position that
// predicts the answer digit, P(1) = softmax over the logits of "0" and "1" only.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "data/pair_stream.h"
#include "distributed/process_group.h"
#include "eval/metrics.h"
#include "model/llava.h"
#include "train/batch.h"
#include "train/group_batch.h"

namespace motif::eval {

struct Scored {
  double p1 = 0.0;
  double logit_diff = 0.0;  // logit("1") - logit("0")
};

// The read-out itself: answer_logits [B, V] (the logits at each answer position) -> per row
// P(1) = softmax([l0, l1])[1] and l1 - l0, with l0, l1 the columns zero_id, one_id (computed in
// double, overflow-free; eval/metrics.h p1_from_logits).
std::vector<Scored> score_answer_logits(const at::Tensor& answer_logits, int64_t zero_id, int64_t one_id);

// Runs the model (no grad) with logits only at the answer positions.
std::vector<Scored> score_batch(model::Llava& model, const train::BatchBuilder& builder, const train::Batch& batch);
// The same read-out for shared-prefix groups (one image + prefix per group, run once).
std::vector<Scored> score_group_batch(model::Llava& model, const train::BatchBuilder& builder, const train::GroupBatch& batch);

// Scores examples in batches of `batch_size` (labels are ignored); `progress` gets (done, total).
// With shared_prefix, consecutive examples of one demo_id within a batch are one shared-prefix
// group (their image and prompt prefix run once: the same scores within 1e-5, faster).
std::vector<Scored> score_examples(model::Llava& model, const train::BatchBuilder& builder,
                                   const std::vector<train::Example>& examples, int64_t batch_size,
                                   const std::function<void(int64_t, int64_t)>& progress = {},
                                   bool shared_prefix = false);

// Scores every example of a shard split; `progress` is called with (done, total). With a feature
// cache policy (train/feature_cache.h) the shards' cached vision features replace the tower. With
// shared_prefix each demo's pairs are scored as one group (same scores within 1e-5, faster);
// batch_size then counts pairs, rounded up to whole groups.
// With a data-parallel `world_group`, every rank reads the same stream and forms the same batches;
// rank r scores batches r, r + w, … and the records are gathered, so every rank returns the whole
// split in the one-process order, with the one-process numbers (same batches: same products).
std::vector<EvalRecord> evaluate_shards(model::Llava& model, const train::BatchBuilder& builder,
                                        const std::string& shards, const std::string& split,
                                        int64_t batch_size, int64_t max_items,
                                        const std::function<void(int64_t, int64_t)>& progress = {},
                                        const data::FeatureCachePolicy& features = {},
                                        bool shared_prefix = false, distributed::ProcessGroup* world_group = nullptr);

}  // namespace motif::eval
