#include "data/pair_stream.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <map>
#include <random>
#include <set>

#include "common/error.h"
#include "common/hashing.h"
#include "common/log.h"
#include "data/build_shards.h"
#include "data/shard_reader.h"

namespace motif::data {

struct PairStream::ShardIndex {
  std::vector<int64_t> images;   // selected by the split filter, storage order
  std::vector<int64_t> offsets;  // pair offsets of all images (num_images + 1)
};

namespace {

uint64_t mix(uint64_t x) { return splitmix64(x); }

// Portable draws (std::uniform_int_distribution differs between standard libraries).
template <typename T>
void fisher_yates(std::vector<T>& v, std::mt19937_64& rng) {
  for (size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[rng() % i]);
}

}  // namespace


std::string StreamState::to_json() const {
  return nlohmann::json{{"epoch", epoch}, {"position", position}, {"fingerprint", fingerprint}}.dump();
}

StreamState StreamState::from_json(const std::string& text) {
  try {
    const auto j = nlohmann::json::parse(text);
    StreamState s;
    s.epoch = j.at("epoch").get<int>();
    s.position = j.at("position").get<int64_t>();
    s.fingerprint = j.at("fingerprint").get<std::string>();
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(fmt::format("stream state: expected {{epoch, position, fingerprint}}: {}", e.what()));
  }
}

PairStream::PairStream(const std::string& dir, PairStreamOptions options)
    : dir_(dir), options_(std::move(options)) {
  const auto& o = options_;
  if (o.world_size < 1 || o.rank < 0 || o.rank >= o.world_size) {
    throw ConfigError(fmt::format("PairStream: rank {} / world_size {} invalid", o.rank, o.world_size));
  }
  if (o.shuffle_buffer < 1 || o.prefetch < 1) {
    throw ConfigError("PairStream: shuffle_buffer and prefetch must be >= 1");
  }
  paths_ = list_shards(dir);
  std::set<std::string> splits_seen;
  for (size_t s = 0; s < paths_.size(); ++s) {
    ShardReader r(paths_[s]);
    if (s == 0) {
      header_ = r.header();
    } else if (r.header().image_size != header_.image_size ||
               r.header().representation != header_.representation) {
      throw DataError(fmt::format("{}: representation {} / image size {} differ from {} ({} / {})",
                                  paths_[s], r.header().representation, r.header().image_size,
                                  paths_[0], header_.representation, header_.image_size));
    }
    shard_features_.push_back(r.features());
    auto idx = std::make_shared<ShardIndex>();
    idx->offsets = r.pair_offsets();
    const auto& sp = r.image_splits();
    for (int64_t i = 0; i < r.num_images(); ++i) {
      splits_seen.insert(sp[static_cast<size_t>(i)]);
      if (!o.split.empty() && sp[static_cast<size_t>(i)] != o.split) continue;
      idx->images.push_back(i);
      total_items_ += o.mode == StreamMode::kGroups ? 1 : r.pairs_of(i);
      total_pairs_ += r.pairs_of(i);
    }
    index_.push_back(std::move(idx));
  }
  if (total_items_ == 0) {
    std::string present;
    for (const auto& s : splits_seen) present += (present.empty() ? "" : ", ") + s;
    throw DataError(fmt::format("{}: no items with split '{}' (splits present: {})", dir,
                                o.split, present));
  }
  uses_features_ = decide_feature_use();
  fingerprint_ = fmt::format("seed={};split={};shuffle={};buffer={};mode={};rank={}/{};even={};"
                             "shards={};items={}", o.seed, o.split, o.shuffle, o.shuffle_buffer,
                             o.mode == StreamMode::kGroups ? "groups" : "pairs", o.rank,
                             o.world_size, o.even_split, paths_.size(), total_items_);
  world_fingerprint_ = fmt::format("seed={};split={};shuffle={};buffer={};mode={};world={};even={};shards={};items={}",
                                   o.seed, o.split, o.shuffle, o.shuffle_buffer,
                                   o.mode == StreamMode::kGroups ? "groups" : "pairs", o.world_size, o.even_split,
                                   paths_.size(), total_items_);
  compute_order(0);
  start_worker();
}

PairStream::~PairStream() { stop_worker(); }

bool PairStream::decide_feature_use() const {
  const auto& policy = options_.features;
  if (policy.use == FeatureCacheUse::kOff) return false;
  MOTIF_CHECK(!policy.vision_hash.empty() && policy.tokens > 0 && policy.dim > 0,
              "PairStream: a feature cache policy needs the session's vision hash and feature shape");
  size_t cached = 0;
  std::string first_missing;
  for (size_t s = 0; s < paths_.size(); ++s) {
    const auto& f = shard_features_[s];
    if (!f.present) {
      if (first_missing.empty()) first_missing = paths_[s];
      continue;
    }
    if (f.vision_hash != policy.vision_hash) {
      throw DataError(fmt::format(
          "{}: dataset {}: stale feature cache: re-run motif cache-features (expected vision hash {} "
          "from this session's vision weights, found {} from '{}'; or set data.use_feature_cache: off)",
          paths_[s], kVisionFeaturesDataset, policy.vision_hash, f.vision_hash, f.source));
    }
    if (f.tokens != policy.tokens || f.dim != policy.dim) {
      throw DataError(fmt::format("{}: dataset {}: cached features are [{}, {}] per image but the model "
                                  "expects [{}, {}]; re-run motif cache-features", paths_[s],
                                  kVisionFeaturesDataset, f.tokens, f.dim, policy.tokens, policy.dim));
    }
    ++cached;
  }
  if (cached == paths_.size()) {
    log_info("{}: using cached vision features ({} shards, hash {})", dir_, cached, policy.vision_hash);
    return true;
  }
  if (policy.use == FeatureCacheUse::kRequire) {
    throw DataError(fmt::format("{}: no cached vision features (data.use_feature_cache: require; {} of {} "
                                "shards cached); run motif cache-features --shards {}", first_missing,
                                cached, paths_.size(), dir_));
  }
  if (cached > 0) {
    log_warn("{}: {} of {} shards have cached vision features (first without: {}); running the vision "
             "tower for all — run motif cache-features to cache the rest", dir_, cached, paths_.size(),
             first_missing);
  }
  return false;
}

void PairStream::compute_order(int epoch) {
  const auto& o = options_;
  std::mt19937_64 rng(mix(o.seed ^ mix(static_cast<uint64_t>(epoch) + 0x51ed)));
  std::vector<uint32_t> shard_order(paths_.size());
  for (size_t i = 0; i < shard_order.size(); ++i) shard_order[i] = static_cast<uint32_t>(i);
  if (o.shuffle) fisher_yates(shard_order, rng);
  std::vector<Key> all;
  all.reserve(static_cast<size_t>(total_items_));
  std::vector<Key> buffer;
  const size_t cap = static_cast<size_t>(o.shuffle_buffer);
  auto emit = [&](Key k) {
    if (!o.shuffle) {
      all.push_back(k);
    } else if (buffer.size() < cap) {
      buffer.push_back(k);
    } else {
      const size_t slot = rng() % cap;
      all.push_back(buffer[slot]);
      buffer[slot] = k;
    }
  };
  for (uint32_t s : shard_order) {
    const auto& idx = *index_[s];
    for (int64_t img : idx.images) {
      if (o.mode == StreamMode::kGroups) {
        emit({s, img, -1});
      } else {
        for (int64_t p = idx.offsets[static_cast<size_t>(img)]; p < idx.offsets[static_cast<size_t>(img) + 1]; ++p) {
          emit({s, img, p});
        }
      }
    }
  }
  fisher_yates(buffer, rng);
  all.insert(all.end(), buffer.begin(), buffer.end());
  const size_t w = static_cast<size_t>(o.world_size), r = static_cast<size_t>(o.rank);
  const size_t n = o.even_split ? all.size() / w * w : all.size();
  order_.clear();
  for (size_t i = r; i < n; i += w) order_.push_back(all[i]);
  epoch_ = epoch;
}

StreamItem PairStream::read_item(const Key& k) {
  // Readers are opened per item batch in the worker; a small cache keeps recent shards open.
  thread_local std::map<std::string, std::shared_ptr<ShardReader>> cache;
  const std::string& path = paths_[k.shard];
  auto it = cache.find(path);
  if (it == cache.end()) {
    if (cache.size() >= 8) cache.erase(cache.begin());
    it = cache.emplace(path, std::make_shared<ShardReader>(path)).first;
  }
  const ShardReader& r = *it->second;
  if (k.pair < 0) {
    Group g;
    g.image = r.read_image(k.image);
    g.shard = path;
    g.image_index = k.image;
    g.pairs = r.read_group_pairs(k.image);
    if (uses_features_) g.features = r.read_features(k.image);
    return g;
  }
  Pair p;
  p.image = r.read_image(k.image);
  p.shard = path;
  p.image_index = k.image;
  p.pair_index = k.pair;
  p.info = r.read_pair(k.pair);
  if (uses_features_) p.features = r.read_features(k.image);
  return p;
}

void PairStream::worker_loop(int64_t from, uint64_t generation) {
  for (int64_t i = from; i < static_cast<int64_t>(order_.size()); ++i) {
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [&] {
        return stop_ || queue_.size() < static_cast<size_t>(options_.prefetch);
      });
      if (stop_ || generation != generation_) return;
    }
    try {
      StreamItem item = read_item(order_[static_cast<size_t>(i)]);
      std::lock_guard<std::mutex> lock(mu_);
      queue_.push_back(std::move(item));
    } catch (...) {
      std::lock_guard<std::mutex> lock(mu_);
      error_ = std::current_exception();
      worker_done_ = true;
      cv_.notify_all();
      return;
    }
    cv_.notify_all();
  }
  std::lock_guard<std::mutex> lock(mu_);
  worker_done_ = true;
  cv_.notify_all();
}

void PairStream::start_worker() {
  std::lock_guard<std::mutex> lock(mu_);
  stop_ = false;
  worker_done_ = false;
  error_ = nullptr;
  queue_.clear();
  ++generation_;
  worker_ = std::thread(&PairStream::worker_loop, this, position_, generation_);
}

void PairStream::stop_worker() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  if (worker_.joinable()) worker_.join();
  std::lock_guard<std::mutex> lock(mu_);
  queue_.clear();
}

std::optional<StreamItem> PairStream::next() {
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait(lock, [&] { return !queue_.empty() || worker_done_; });
  if (queue_.empty()) {
    if (error_) std::rethrow_exception(error_);
    return std::nullopt;
  }
  StreamItem item = std::move(queue_.front());
  queue_.pop_front();
  ++position_;
  lock.unlock();
  cv_.notify_all();
  return item;
}

std::optional<Group> PairStream::next_group() {
  MOTIF_CHECK(options_.mode == StreamMode::kGroups, "next_group() on a stream in pair mode");
  auto item = next();
  if (!item) return std::nullopt;
  return std::get<Group>(std::move(*item));
}

std::optional<Pair> PairStream::next_pair() {
  MOTIF_CHECK(options_.mode == StreamMode::kPairs, "next_pair() on a stream in group mode");
  auto item = next();
  if (!item) return std::nullopt;
  return std::get<Pair>(std::move(*item));
}

void PairStream::start_epoch(int epoch) {
  StreamState s;
  s.epoch = epoch;
  s.position = 0;
  s.fingerprint = fingerprint_;
  restore(s);
}

StreamState PairStream::state() const {
  std::lock_guard<std::mutex> lock(mu_);
  return {epoch_, position_, fingerprint_};
}

void PairStream::restore(const StreamState& s) {
  if (s.fingerprint != fingerprint_) {
    throw ConfigError(fmt::format("stream state from another configuration or shard set:\n  saved  "
                                  "{}\n  stream {}", s.fingerprint, fingerprint_));
  }
  if (s.position < 0 || s.position > static_cast<int64_t>(order_.size())) {
    throw ConfigError(fmt::format("stream state: position {} outside [0, {}]", s.position, order_.size()));
  }
  stop_worker();
  if (s.epoch != epoch_) compute_order(s.epoch);
  position_ = s.position;
  start_worker();
}

}  // namespace motif::data
