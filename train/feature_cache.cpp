#include "train/feature_cache.h"

#include <torch/torch.h>

#include <cstring>

#include "common/error.h"
#include "common/log.h"
#include "model/vision_hash.h"
#include "train/session.h"

namespace motif::train {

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
  p.vision_hash = model::vision_hash_hex(model::vision_weights_hash(*model));
  p.tokens = model->config.image_tokens();
  p.dim = model->config.vision.hidden_size;
  return p;
}

data::FeatureCachePolicy feature_cache_policy(const Session& session) {
  auto model = session.model;
  return feature_cache_policy(model, data::parse_feature_cache_use(session.config.data.use_feature_cache,
                                                                   "data.use_feature_cache"));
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
