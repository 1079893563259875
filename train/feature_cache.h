// The session side of the frozen-tower feature cache (`motif cache-features`, data/SHARDS.md):
// the policy a PairStream checks shard caches against — this session's vision hash
// (model/vision_hash.h) and feature shape [T, Dv] — and the conversion of a cached item into the
// Example that BatchBuilder turns into LlavaInputs.vision_features.
#pragma once

#include <string>

#include "data/pair_stream.h"
#include "model/llava.h"
#include "train/batch.h"

namespace motif::train {

struct Session;

// From data.use_feature_cache and the session's current vision weights (call after
// select_trainable: train.bf16 casts the frozen tower, which changes the hash). A tower that
// trains (trainable.vision_tower, or LoRA inside it) has no stable features: auto turns the cache
// off (logged), require is a ConfigError.
data::FeatureCachePolicy feature_cache_policy(const Session& session);
data::FeatureCachePolicy feature_cache_policy(model::Llava& model, data::FeatureCacheUse use);

// Cached features of one image as a tensor [T, Dv] (bf16 or f32, as stored); undefined if empty.
at::Tensor features_tensor(const data::ImageFeatures& features);

// An Example of a streamed pair (with its cached features when the stream carries them), or of
// pair k of a group.
Example example_from(const data::Pair& pair);
Example example_from(const data::Group& group, size_t k);

}  // namespace motif::train
