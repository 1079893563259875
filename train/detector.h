// The success detector's read-out, as MotIF's model_vqa_probs.py does it: at the position that
// predicts the answer digit, P(1) = softmax over the logits of "0" and "1" only.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "data/pair_stream.h"
#include "model/llava.h"
#include "train/batch.h"
#include "train/metrics.h"

namespace motif::train {

struct Scored {
  double p1 = 0.0;
  double logit_diff = 0.0;  // logit("1") - logit("0")
};

// Runs the model (no grad) with logits only at the answer positions.
std::vector<Scored> score_batch(model::Llava& model, const BatchBuilder& builder, const Batch& batch);

// Scores every example of a shard split; `progress` is called with (done, total). With a feature
// cache policy (train/feature_cache.h) the shards' cached vision features replace the tower.
std::vector<EvalRecord> evaluate_shards(model::Llava& model, const BatchBuilder& builder,
                                        const std::string& shards, const std::string& split,
                                        int64_t batch_size, int64_t max_items,
                                        const std::function<void(int64_t, int64_t)>& progress = {},
                                        const data::FeatureCachePolicy& features = {});

}  // namespace motif::train
