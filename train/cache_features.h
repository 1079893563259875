// `motif cache-features`: runs the frozen vision tower once over every image of a shard folder and
// stores model->vision_features(pixel_values) [N, T, Dv] in each shard (/features/vision_features,
// data/SHARDS.md) with the tower's vision hash, so training and evaluation skip the tower.
//
// Idempotent: a shard whose cache already has this hash, dtype and shape is skipped; any other
// cache (other weights, dtype, shape) is replaced; force rewrites every shard. Each shard is
// rewritten through a copy renamed into place (data/shard_features.h): a crash leaves the old shard.
#pragma once

#include <cstdint>
#include <string>

#include "model/llava.h"

namespace motif::train {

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

}  // namespace motif::train
