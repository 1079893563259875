// `motif shards inspect DIR`: counts per split, category, agent and label, and the schema.
#pragma once

#include <cstdint>
#include <map>
#include <string>

namespace motif::data {

struct ShardStats {
  int schema_version = 0;
  std::string representation;
  int image_size = 0;
  int shards = 0;
  int64_t images = 0, pairs = 0;
  std::map<std::string, int64_t> images_per_split;
  std::map<std::string, int64_t> pairs_per_split, pairs_per_category, pairs_per_agent;
  std::map<std::string, int64_t> pairs_per_label;  // "positive" / "negative"
  // Cached vision features (motif cache-features): "<hash> <dtype> [T, Dv]" -> shards; "none".
  std::map<std::string, int64_t> feature_caches;
};

// Reads every shard of `dir` (metadata columns only). DataError when shards disagree on
// schema version, representation or image size.
ShardStats inspect_shards(const std::string& dir);

std::string stats_to_text(const ShardStats& s);
std::string stats_to_json(const ShardStats& s);

}  // namespace motif::data
