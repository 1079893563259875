// Streaming reader over a folder of shards, for training and evaluation.
//
// The order of an epoch is a pure function of (seed, epoch) and the shard folder:
//   1. shards in a seeded permutation (file-name order without shuffle);
//   2. each shard's items in storage order (groups: one per image; pairs: one per pair),
//      filtered by split;
//   3. a shuffle buffer of `shuffle_buffer` items (the next item replaces a uniformly drawn slot
//      which is emitted; the remainder is Fisher-Yates shuffled at the end) — mixes across shards
//      while reading nearly sequentially;
//   4. rank r of world_size w takes items r, r + w, r + 2w, ... (with even_split the tail is
//      dropped so every rank yields exactly floor(n / w) items).
// Only keys are shuffled; a background thread reads images and pairs ahead (prefetch queue).
// Cached vision features (`motif cache-features`): with options.features.use auto/require, every
// shard's cache is checked against the session's vision hash and [tokens, dim] at construction
// (a mismatch is a DataError naming the shard: "stale feature cache: re-run motif cache-features");
// when every shard has a matching cache, items carry it in `features` (auto falls back to pixels,
// with a warning, when some shards have none; require makes that an error).
// state() is (epoch, position); restore() resumes exactly there.
//
// Usage (trainer):
//   PairStreamOptions o;  o.split = "train";  o.seed = 1;  o.rank = r;  o.world_size = w;
//   PairStream stream("shards/", o);
//   stream.start_epoch(epoch);
//   while (auto pair = stream.next_pair()) { ... pair->image (RGB S x S x 3), pair->info ... }
//   save(stream.state().to_json());  ...  stream.restore(StreamState::from_json(saved));
#pragma once

#include <opencv2/core.hpp>

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include "common/enum_names.h"
#include "data/shard_format.h"

namespace motif::data {

enum class StreamMode { kGroups, kPairs };

// data.use_feature_cache: off (always run the tower), auto (use a complete matching cache),
// require (error unless every shard has a matching cache).
enum class FeatureCacheUse { kOff, kAuto, kRequire };
inline constexpr EnumName<FeatureCacheUse> kFeatureCacheUses[] = {
    {"auto", FeatureCacheUse::kAuto}, {"off", FeatureCacheUse::kOff}, {"require", FeatureCacheUse::kRequire}};

// What cached features must match to stand in for the session's vision tower.
struct FeatureCachePolicy {
  FeatureCacheUse use = FeatureCacheUse::kOff;
  std::string vision_hash;      // weights::vision_hash_hex(vision_weights_hash(model)) of the session
  int64_t tokens = 0, dim = 0;  // the model's [T, Dv] per image
};

struct PairStreamOptions {
  std::string split;          // only items of this split; "" = every split
  uint64_t seed = 0;
  bool shuffle = true;
  int shuffle_buffer = 1024;  // items
  StreamMode mode = StreamMode::kPairs;
  int rank = 0;
  int world_size = 1;
  bool even_split = true;     // every rank yields the same count (drop the tail)
  int prefetch = 64;          // items read ahead by the background thread
  FeatureCachePolicy features;  // default: off (items carry no features)
};

// One image with all its pairs (1 positive + negatives, in storage order).
struct Group {
  cv::Mat image;  // RGB uint8, S x S x 3
  std::string shard;
  int64_t image_index = 0;  // within the shard
  std::vector<PairInfo> pairs;
  ImageFeatures features;   // cached [T, Dv] when the stream uses the cache, else empty
};

struct Pair {
  cv::Mat image;
  std::string shard;
  int64_t image_index = 0;
  int64_t pair_index = 0;  // within the shard
  PairInfo info;
  ImageFeatures features;   // cached [T, Dv] when the stream uses the cache, else empty
};

using StreamItem = std::variant<Group, Pair>;

struct StreamState {
  int epoch = 0;
  int64_t position = 0;      // items already returned by next() in this epoch, on this rank
  std::string fingerprint;   // options + data the position refers to; checked by restore()
  std::string to_json() const;
  static StreamState from_json(const std::string& text);
};

class PairStream {
 public:
  PairStream(const std::string& dir, PairStreamOptions options);
  ~PairStream();
  PairStream(const PairStream&) = delete;
  PairStream& operator=(const PairStream&) = delete;

  // Next item of the epoch on this rank; nullopt at its end. Rethrows read errors
  // (DataError naming the shard file and dataset).
  std::optional<StreamItem> next();
  std::optional<Group> next_group();  // mode kGroups only
  std::optional<Pair> next_pair();    // mode kPairs only

  // Restarts at the beginning of `epoch`.
  void start_epoch(int epoch);
  StreamState state() const;
  // ConfigError when the state comes from a stream with other options or other shards.
  void restore(const StreamState& state);

  int64_t size() const { return static_cast<int64_t>(order_.size()); }  // items per epoch, this rank
  // The options and data every rank of one world shares (the state's fingerprint without the rank).
  const std::string& world_fingerprint() const { return world_fingerprint_; }
  int64_t total_items() const { return total_items_; }                  // all ranks, after split filter
  int64_t total_pairs() const { return total_pairs_; }                  // pairs in those items
  const ShardHeader& header() const { return header_; }
  const std::vector<std::string>& shards() const { return paths_; }
  // Per shard (same order as shards()): its cached features, if any.
  const std::vector<ShardFeatureInfo>& shard_features() const { return shard_features_; }
  // True when items carry cached features (decided at construction from options.features).
  bool uses_feature_cache() const { return uses_features_; }

 private:
  struct Key {
    uint32_t shard;
    int64_t image;
    int64_t pair;  // -1 in group mode
  };
  struct ShardIndex;
  void compute_order(int epoch);
  void start_worker();
  void stop_worker();
  void worker_loop(int64_t from, uint64_t generation);
  StreamItem read_item(const Key& k);
  bool decide_feature_use() const;

  std::string dir_;
  PairStreamOptions options_;
  ShardHeader header_;
  std::vector<std::string> paths_;
  std::vector<std::shared_ptr<ShardIndex>> index_;
  std::vector<ShardFeatureInfo> shard_features_;
  bool uses_features_ = false;
  int64_t total_items_ = 0;
  int64_t total_pairs_ = 0;
  std::string fingerprint_;
  std::string world_fingerprint_;

  int epoch_ = 0;
  int64_t position_ = 0;
  std::vector<Key> order_;

  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<StreamItem> queue_;
  std::exception_ptr error_;
  bool stop_ = false;
  bool worker_done_ = false;
  uint64_t generation_ = 0;
  std::thread worker_;
};

}  // namespace motif::data
