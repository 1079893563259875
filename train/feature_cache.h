// The frozen-tower feature cache (docs/shards.md), both halves:
//  * writing it — `motif cache-features` runs the frozen vision tower once over every image of a
//    shard folder and stores model->vision_features(pixel_values) [N, T, Dv] in each shard
//    (/features/vision_features) with the tower's vision hash, so training and evaluation skip the
//    tower. Idempotent: a shard whose cache already has this hash, dtype and shape is skipped; any
//    other cache (other weights, dtype, shape) is replaced; force rewrites every shard. Each shard
//    is rewritten through a copy renamed into place (data/shard_features.h): a crash leaves the old
//    shard.
//  * reading it — the policy a PairStream checks shard caches against (the session's vision hash,
//    weights/vision_hash.h, and feature shape [T, Dv]) and the conversion of a cached item into the
//    Example that BatchBuilder turns into LlavaInputs.vision_features.
#pragma once

#include <cstdint>
#include <string>

#include "data/pair_stream.h"
#include "model/llava.h"
#include "train/batch.h"

namespace motif::train {

struct Session;

// ---- writing the cache (motif cache-features) ----

struct CacheFeaturesOptions {
  std::string dtype = "auto";  // storage: bf16 | f32 | auto (= the tower's dtype: lossless)
  int64_t batch = 16;          // images per tower forward
  bool force = false;          // rewrite shards whose cache is already current
  std::string source;          // recorded with the features, e.g. "run out/demo/run"
};

struct CacheFeaturesResult {
  std::string vision_hash, dtype;
  int64_t shards_written = 0, shards_skipped = 0;
  int64_t images = 0;  // images whose features were computed (skipped shards excluded)
  double seconds = 0;  // wall time of the computed shards (tower + writing)
  double images_per_second() const { return seconds > 0 ? static_cast<double>(images) / seconds : 0.0; }
};

// Logs progress (images, images/s, ETA) at most every 2 s.
CacheFeaturesResult cache_features(model::Llava& model, const std::string& shards_dir,
                                   const CacheFeaturesOptions& options);


// ---- reading it ----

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
