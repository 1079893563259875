#include "train/feature_cache.h"

#include <torch/torch.h>

#include <chrono>
#include <cstring>
#include <memory>
#include <vector>

#include "common/error.h"
#include "common/folder_lock.h"
#include "common/output_policy.h"
#include "common/log.h"
#include "data/build_shards.h"
#include "data/shard_features.h"
#include "data/shard_reader.h"
#include "train/batch.h"
#include "train/session.h"
#include "weights/vision_hash.h"

namespace motif::train {
namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

CacheFeaturesResult cache_features(model::Llava& model, const std::string& dir, const CacheFeaturesOptions& o) {
  MOTIF_CHECK(o.batch > 0, "cache-features: --batch must be positive, got {}", o.batch);
  const auto tower_dtype = model->vision_model->class_embedding.scalar_type();
  std::string dtype = o.dtype;
  if (dtype == "auto") dtype = tower_dtype == at::kBFloat16 ? "bf16" : "f32";
  if (dtype != "bf16" && dtype != "f32") {
    throw ConfigError(fmt::format("cache-features: --dtype '{}': expected bf16, f32 or auto", o.dtype));
  }
  const auto store_dtype = dtype == "bf16" ? at::kBFloat16 : at::kFloat;
  const auto& cfg = model->config;
  data::ShardFeatureInfo info;
  info.dtype = dtype;
  info.tokens = cfg.image_tokens();
  info.dim = cfg.vision.hidden_size;
  info.vision_hash = weights::vision_hash_hex(weights::vision_weights_hash(*model));
  info.source = o.source;

  CacheFeaturesResult result;
  result.vision_hash = info.vision_hash;
  result.dtype = dtype;
  const auto paths = data::list_shards(dir);
  // One writer per shard folder: a second cache-features is refused (common/folder_lock.h); the lock
  // file is listed in the folder's marker, so build-shards still replaces the folder as its own.
  FolderLock lock(dir, "motif cache-features");
  if (output_marker_kind(dir) == OutputKind::kShards) add_to_output_marker(dir, kFolderLockFile);
  // Which shards need work, and how many images that is (for the ETA).
  std::vector<std::string> todo;
  int64_t total = 0;
  for (const auto& path : paths) {
    data::ShardReader r(path);
    const auto& f = r.features();
    const bool current = f.present && f.vision_hash == info.vision_hash && f.dtype == info.dtype &&
                         f.tokens == info.tokens && f.dim == info.dim;
    if (current && !o.force) {
      log_info("{}: features already cached (hash {}, {}); skipped", path, f.vision_hash, f.dtype);
      ++result.shards_skipped;
      continue;
    }
    if (f.present) {
      log_info("{}: replacing cached features (hash {} {} [{}, {}])", path, f.vision_hash, f.dtype, f.tokens,
               f.dim);
    }
    todo.push_back(path);
    total += r.num_images();
  }
  log_info("cache-features: {} images in {} of {} shards, vision hash {}, [{}, {}] {}, batch {}", total,
           todo.size(), paths.size(), info.vision_hash, info.tokens, info.dim, dtype, o.batch);

  model->eval();
  at::NoGradGuard no_grad;
  const auto t0 = Clock::now();
  auto last_log = t0;
  int64_t done = 0;
  for (size_t s = 0; s < todo.size(); ++s) {
    const auto& path = todo[s];
    auto reader = std::make_unique<data::ShardReader>(path);
    data::ShardFeatureWriter writer(path, reader->header(), reader->num_images(), reader->num_pairs(), info);
    const int64_t n = reader->num_images();
    for (int64_t first = 0; first < n; first += o.batch) {
      const int64_t count = std::min(o.batch, n - first);
      std::vector<at::Tensor> pixels;
      for (int64_t i = first; i < first + count; ++i) {
        pixels.push_back(model_pixel_values(reader->read_image(i), cfg.vision.image_size));
      }
      const auto features = model->vision_features(at::stack(pixels)).to(store_dtype).contiguous();  // [n, T, Dv]
      MOTIF_CHECK(features.size(1) == info.tokens && features.size(2) == info.dim,
                  "vision_features returned {} but the config says [{}, {}]", c10::str(features.sizes()),
                  info.tokens, info.dim);
      writer.write(first, count, features.data_ptr());
      done += count;
      const auto now = Clock::now();
      if (now - last_log >= std::chrono::seconds(2) || done == total) {
        last_log = now;
        const double el = std::chrono::duration<double>(now - t0).count();
        const double rate = static_cast<double>(done) / std::max(el, 1e-9);
        log_info("cache-features: {}/{} images (shard {}/{}), {:.1f} images/s, ETA {}", done, total, s + 1,
                 todo.size(), rate, format_duration(static_cast<double>(total - done) / std::max(rate, 1e-9)));
      }
    }
    reader.reset();
    writer.finish();
    ++result.shards_written;
  }
  result.images = done;
  result.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  log_info("cache-features: {} images in {:.2f}s ({:.1f} images/s); {} shards written, {} already current",
           result.images, result.seconds, result.images_per_second(), result.shards_written,
           result.shards_skipped);
  return result;
}


data::FeatureCachePolicy feature_cache_policy(model::Llava& model, data::FeatureCacheUse use) {
  data::FeatureCachePolicy p;
  p.use = use;
  if (use == data::FeatureCacheUse::kOff) return p;
  std::string trains;
  for (const auto& item : model->vision_model->named_parameters(/*recurse=*/true)) {
    if (item.value().requires_grad()) {
      trains = item.key();
      break;
    }
  }
  if (!trains.empty()) {
    if (use == data::FeatureCacheUse::kRequire) {
      throw ConfigError(fmt::format("data.use_feature_cache: require, but the vision tower trains "
                                    "(vision_tower.vision_model.{} requires grad): cached features "
                                    "would go stale after the first step", trains));
    }
    log_info("feature cache: off (the vision tower trains)");
    p.use = data::FeatureCacheUse::kOff;
    return p;
  }
  p.vision_hash = weights::vision_hash_hex(weights::vision_weights_hash(*model));
  p.tokens = model->config.image_tokens();
  p.dim = model->config.vision.hidden_size;
  return p;
}

data::FeatureCachePolicy feature_cache_policy(const Session& session) {
  auto model = session.model;
  return feature_cache_policy(model, session.config.data.use_feature_cache);
}

at::Tensor features_tensor(const data::ImageFeatures& f) {
  if (f.empty()) return at::Tensor();
  const auto dtype = f.dtype == "bf16" ? at::kBFloat16 : at::kFloat;
  auto t = at::empty({f.tokens, f.dim}, at::TensorOptions().dtype(dtype));
  MOTIF_CHECK(static_cast<size_t>(t.numel() * t.element_size()) == f.bytes.size(),
              "cached features: {} bytes for [{}, {}] {}", f.bytes.size(), f.tokens, f.dim, f.dtype);
  std::memcpy(t.data_ptr(), f.bytes.data(), f.bytes.size());
  return t;
}

namespace {

Example example_of(const cv::Mat& image, const data::PairInfo& info, const data::ImageFeatures& features) {
  Example ex;
  ex.image = image;
  ex.task = info.task;
  ex.motion = info.motion;
  ex.label = info.label;
  ex.category = info.category;
  ex.agent = info.agent;
  ex.split = info.split;
  ex.demo_id = info.demo_id;
  ex.vision_features = features_tensor(features);
  return ex;
}

}  // namespace

Example example_from(const data::Pair& p) { return example_of(p.image, p.info, p.features); }

Example example_from(const data::Group& g, size_t k) { return example_of(g.image, g.pairs.at(k), g.features); }

}  // namespace motif::train
