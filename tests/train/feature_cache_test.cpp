// The frozen-tower feature cache (`motif cache-features`, docs/shards.md): cached features equal
// the tower's (f32 exactly, bf16 = the f32 features rounded to bf16), loss, gradients and eval P(1)
// with the cache equal those without it, a cache of other vision weights is a "stale feature cache"
// error, schema v1 shards still load, a truncated or corrupt features dataset is an error naming
// the file and dataset, re-running is a no-op, and an interrupted rewrite leaves the shard intact.
//
// One shard folder (`motif synth` + `motif build-shards`, 28 px, the tiny model's size) is built per
// test binary; tests that write caches work on copies of it.
#include <H5Cpp.h>
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <torch/torch.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "common/error.h"
#include "data/build_shards.h"
#include "data/pair_stream.h"
#include "data/shard_features.h"
#include "data/shard_reader.h"
#include "eval/detector.h"
#include "model/linear.h"
#include "tests/support/test_support.h"
#include "train/batch.h"
#include "train/feature_cache.h"
#include "train/session.h"
#include "train/train_config.h"
#include "weights/vision_hash.h"

namespace motif::train {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

// Shards of `motif synth` demos for the tiny model (28 px), built once per binary.
const std::string& base_shards() {
  static const std::string shards = [] {
    const auto dir = test::temp_dir("featcache_shards");
    std::string log;
    if (test::run_command(fmt::format("{} synth --out {}/synth --human 8 --robot 8 --seed 3", test::motif_binary(),
                                      dir),
                          &log) != 0) {
      ADD_FAILURE() << "motif synth failed:\n" << log;
      return std::string();
    }
    if (test::run_command(fmt::format("{0} build-shards --manifest {1}/synth/manifest.json --root {1}/synth "
                                      "--out {1}/shards --representation traj --negatives 3 --image-size 28 "
                                      "--demos-per-shard 6",
                                      test::motif_binary(), dir),
                          &log) != 0) {
      ADD_FAILURE() << "motif build-shards failed:\n" << log;
      return std::string();
    }
    return dir + "/shards";
  }();
  return shards;
}

// A private copy of the shard folder (tests that write caches must not share one).
std::string copy_shards(const std::string& tag) {
  const auto dir = test::temp_dir(tag) + "/shards";
  fs::copy(base_shards(), dir, fs::copy_options::recursive);
  return dir;
}

std::vector<std::string> tiny_overrides(const std::string& shards, int64_t init_seed) {
  return {"tokenizer=" + test::fixture("hf-tiny/tokenizer/tokenizer.model"), "data.shards=" + shards,
          "train.threads=1", fmt::format("model.init_seed={}", init_seed)};
}

// The tiny training session exactly as `motif train` builds it (LoRA + projector train).
Session tiny_session(const std::string& shards, int64_t init_seed = 1) {
  Session s = open_session(load_train_config(test::repo_root() + "/configs/tiny.yaml", tiny_overrides(shards, init_seed)));
  select_trainable(s);
  return s;
}

CacheFeaturesOptions cache_options(const std::string& dtype, int64_t batch = 4) {
  CacheFeaturesOptions o;
  o.dtype = dtype;
  o.batch = batch;
  o.source = "feature_cache_test";
  return o;
}

data::FeatureCachePolicy policy_of(Session& s, data::FeatureCacheUse use) {
  return feature_cache_policy(s.model, use);
}

// The first n pairs of the (unshuffled) stream as Examples.
std::vector<Example> first_examples(const std::string& shards, const data::FeatureCachePolicy& policy, size_t n,
                                    bool* used_cache = nullptr) {
  data::PairStreamOptions o;
  o.shuffle = false;
  o.split = "train";
  o.features = policy;
  data::PairStream stream(shards, o);
  if (used_cache) *used_cache = stream.uses_feature_cache();
  stream.start_epoch(0);
  std::vector<Example> out;
  while (out.size() < n) {
    auto p = stream.next_pair();
    if (!p) break;
    out.push_back(example_from(*p));
  }
  return out;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an error";
  return "";
}

void set_schema_version(const std::string& path, int64_t version) {
  H5::H5File f(path, H5F_ACC_RDWR);
  f.removeAttr("schema_version");
  data::h5::write_attr(f, "schema_version", version);
}

struct FeatureCacheTest : ::testing::Test {
  void SetUp() override { ASSERT_FALSE(base_shards().empty()) << "no shards"; }
};

TEST_F(FeatureCacheTest, VisionHashIdentifiesTheTowerWeights) {
  auto a = tiny_session(base_shards(), 1), b = tiny_session(base_shards(), 1), c = tiny_session(base_shards(), 2);
  const uint64_t ha = weights::vision_weights_hash(*a.model);
  EXPECT_EQ(ha, weights::vision_weights_hash(*b.model));
  EXPECT_NE(ha, weights::vision_weights_hash(*c.model)) << "another init seed must give another hash";
  EXPECT_EQ(weights::vision_hash_hex(ha).size(), 16u);
  {  // one element of one tensor changes the hash
    at::NoGradGuard no_grad;
    auto w = b.model->vision_model->position_embedding;
    w.view(-1)[7] += 1e-6f;
  }
  EXPECT_NE(ha, weights::vision_weights_hash(*b.model));
  {  // dtype is part of the identity (train.bf16 casts the frozen tower)
    at::NoGradGuard no_grad;
    for (auto& p : c.model->vision_model->parameters()) p.set_data(p.to(at::kBFloat16));
  }
  const uint64_t hc_bf16 = weights::vision_weights_hash(*c.model);
  auto c2 = tiny_session(base_shards(), 2);
  EXPECT_NE(hc_bf16, weights::vision_weights_hash(*c2.model));
}

// train.bf16: the frozen linears' weights and the frozen token table become bf16, every other
// frozen tensor (norms, the tower's embeddings, biases) stays fp32 so activations stay fp32,
// trainable tensors are fp32 masters — also from a bf16 model (model.dtype bf16, as the 7B
// config), whose trainable projector is widened to fp32. The tower's hash changes with its
// linears' dtype. The bf16 token table gives the logits of the fp32 one bit for bit (its rows
// widen exactly).
TEST_F(FeatureCacheTest, Bf16SessionHasBf16FrozenLinearsAndTokenTableAndFp32EverythingElse) {
  for (const std::string stored : {"f32", "bf16"}) {
    auto overrides = tiny_overrides(base_shards(), 1);
    overrides.push_back("train.bf16=true");
    overrides.push_back("model.dtype=" + stored);
    Session s = open_session(load_train_config(test::repo_root() + "/configs/tiny.yaml", overrides));
    select_trainable(s);
    int64_t bf16_linears = 0;
    for (const auto& module : s.model->modules(/*include_self=*/false)) {
      auto* linear = module->as<model::LinearImpl>();
      if (linear == nullptr) continue;
      const auto expected = linear->weight.requires_grad() ? at::kFloat : at::kBFloat16;
      EXPECT_EQ(linear->weight.scalar_type(), expected) << stored;
      bf16_linears += expected == at::kBFloat16;
    }
    EXPECT_GT(bf16_linears, 0);
    int64_t fp32_frozen = 0;
    for (const auto& item : s.model->named_parameters()) {
      if (item.value().scalar_type() == at::kBFloat16) continue;  // a linear's weight, checked above
      EXPECT_EQ(item.value().scalar_type(), at::kFloat) << stored << ": " << item.key();
      fp32_frozen += !item.value().requires_grad();
    }
    EXPECT_GT(fp32_frozen, 0) << "norms and the tower's embeddings stay fp32";
    ASSERT_FALSE(s.trainable.empty());
    for (const auto& [name, t] : s.trainable) EXPECT_EQ(t.scalar_type(), at::kFloat) << stored << ": " << name;
    EXPECT_NE(weights::vision_weights_hash(*s.model), weights::vision_weights_hash(*tiny_session(base_shards(), 1).model));

    auto& table = s.model->language_model->model->embed_tokens_weight;
    EXPECT_EQ(table.scalar_type(), at::kBFloat16) << stored << ": the frozen token table";
    s.model->eval();
    if (s.adapter) s.adapter->set_training(false);
    const auto batch = s.builder->build(first_examples(base_shards(), {}, 4));
    auto logits = [&] {
      c10::InferenceMode inference;
      model::ForwardOptions opts;
      opts.full_logits = true;
      auto in = batch.inputs;
      in.labels = at::Tensor();
      return s.model->forward(in, opts).logits;
    };
    const auto with_bf16_table = logits();
    EXPECT_EQ(with_bf16_table.scalar_type(), at::kFloat) << "fp32 activations";
    {
      at::NoGradGuard no_grad;
      table.set_data(table.to(at::kFloat));
    }
    EXPECT_TRUE(at::equal(with_bf16_table, logits())) << stored << ": the widened table's logits";
  }
}

TEST_F(FeatureCacheTest, CachedFeaturesEqualTheTower) {
  const auto f32_dir = copy_shards("featcache_f32"), bf16_dir = copy_shards("featcache_bf16");
  auto s = tiny_session(f32_dir);
  const auto r32 = cache_features(s.model, f32_dir, cache_options("auto"));
  EXPECT_EQ(r32.dtype, "f32") << "auto stores the tower's dtype";
  const auto r16 = cache_features(s.model, bf16_dir, cache_options("bf16"));
  EXPECT_EQ(r16.vision_hash, r32.vision_hash);
  EXPECT_GT(r32.images, 0);
  EXPECT_EQ(r32.shards_written, static_cast<int64_t>(data::list_shards(f32_dir).size()));
  s.model->eval();
  at::NoGradGuard no_grad;
  int64_t images = 0;
  for (const auto& name : data::list_shards(f32_dir)) {
    const auto file = fs::path(name).filename().string();
    data::ShardReader r32r(f32_dir + "/" + file), r16r(bf16_dir + "/" + file);
    ASSERT_TRUE(r32r.features().present);
    EXPECT_EQ(r32r.header().schema_version, data::kShardSchemaVersion);
    EXPECT_EQ(r32r.features().vision_hash, r32.vision_hash);
    EXPECT_EQ(r32r.features().tokens, s.model_config.image_tokens());
    EXPECT_EQ(r32r.features().dim, s.model_config.vision.hidden_size);
    EXPECT_EQ(r16r.features().dtype, "bf16");
    // The tower on the same batches of 4 (GEMM blocking depends on the batch) must match bit for bit.
    for (int64_t first = 0; first < r32r.num_images(); first += 4) {
      std::vector<at::Tensor> pixels;
      for (int64_t i = first; i < std::min<int64_t>(first + 4, r32r.num_images()); ++i) {
        pixels.push_back(model_pixel_values(r32r.read_image(i), s.model_config.vision.image_size));
      }
      const auto direct = s.model->vision_features(at::stack(pixels));  // [n, T, Dv]
      for (int64_t k = 0; k < direct.size(0); ++k) {
        const auto cached = features_tensor(r32r.read_features(first + k));
        const auto cached16 = features_tensor(r16r.read_features(first + k));
        ASSERT_EQ(cached.scalar_type(), at::kFloat);
        ASSERT_EQ(cached16.scalar_type(), at::kBFloat16);
        EXPECT_TRUE(at::equal(cached, direct[k])) << file << " image " << first + k << " max |diff| "
                                                  << (cached - direct[k]).abs().max().item<double>();
        // bf16: exactly the f32 features rounded to nearest bf16 (8 significant bits: rel. error <= 2^-8).
        EXPECT_TRUE(at::equal(cached16, direct[k].to(at::kBFloat16))) << file << " image " << first + k;
        const double rel = ((cached16.to(at::kFloat) - direct[k]).abs() / direct[k].abs().clamp_min(1e-30))
                               .max()
                               .item<double>();
        EXPECT_LE(rel, std::ldexp(1.0, -8));
        ++images;
      }
    }
  }
  EXPECT_EQ(images, r32.images);
}

// Forward + backward of the answer loss (motif train's default) on one batch.
struct LossAndGrads {
  double loss = 0;
  std::vector<at::Tensor> grads;
};
LossAndGrads loss_and_grads(Session& s, const Batch& batch) {
  for (auto& [name, t] : s.trainable) t.mutable_grad() = at::Tensor();
  model::LlavaInputs in = batch.inputs;
  in.labels = at::Tensor();
  model::ForwardOptions opts;
  opts.full_logits = false;
  opts.logit_positions = batch.answer_positions.unsqueeze(1);
  auto logits = s.model->forward(in, opts).logits.squeeze(1).to(at::kFloat);
  auto targets = at::where(batch.answer_labels == 1, s.builder->digit_id(1), s.builder->digit_id(0));
  auto loss = at::cross_entropy_loss(logits, targets);
  loss.backward();
  LossAndGrads out;
  out.loss = loss.item<double>();
  for (auto& [name, t] : s.trainable) out.grads.push_back(t.grad().defined() ? t.grad().clone() : at::zeros_like(t));
  return out;
}

TEST_F(FeatureCacheTest, LossAndGradientsEqualWithoutTheCache) {
  const auto dir = copy_shards("featcache_grads");
  auto s = tiny_session(dir);
  cache_features(s.model, dir, cache_options("f32"));
  s.model->eval();  // no LoRA dropout: both paths see the same network
  if (s.adapter) s.adapter->set_training(false);
  bool used = false, used_off = true;
  const auto with = first_examples(dir, policy_of(s, data::FeatureCacheUse::kRequire), 8, &used);
  const auto without = first_examples(dir, policy_of(s, data::FeatureCacheUse::kOff), 8, &used_off);
  ASSERT_TRUE(used);
  ASSERT_FALSE(used_off);
  ASSERT_EQ(with.size(), 8u);
  const auto b_with = s.builder->build(with), b_without = s.builder->build(without);
  ASSERT_TRUE(b_with.inputs.vision_features.defined());
  EXPECT_FALSE(b_with.inputs.pixel_values.defined()) << "the cached batch must not run the tower";
  ASSERT_TRUE(b_without.inputs.pixel_values.defined());
  EXPECT_TRUE(at::equal(b_with.inputs.input_ids, b_without.inputs.input_ids));
  const auto a = loss_and_grads(s, b_with), b = loss_and_grads(s, b_without);
  EXPECT_NEAR(a.loss, b.loss, 1e-6);
  ASSERT_EQ(a.grads.size(), b.grads.size());
  ASSERT_FALSE(a.grads.empty());
  double grad_mass = 0;
  for (size_t i = 0; i < a.grads.size(); ++i) {
    EXPECT_TRUE(test::all_close(s.trainable[i].first, a.grads[i], b.grads[i], 1e-6));
    grad_mass += b.grads[i].abs().sum().item<double>();
  }
  EXPECT_GT(grad_mass, 0.0) << "the comparison must involve non-zero gradients";
}

TEST_F(FeatureCacheTest, EvalP1EqualsWithoutTheCache) {
  const auto dir = copy_shards("featcache_eval");
  auto s = tiny_session(dir);
  cache_features(s.model, dir, cache_options("f32"));
  s.model->eval();
  if (s.adapter) s.adapter->set_training(false);
  const auto with = eval::evaluate_shards(s.model, *s.builder, dir, "val", 8, 0, {},
                                    policy_of(s, data::FeatureCacheUse::kRequire));
  const auto without = eval::evaluate_shards(s.model, *s.builder, dir, "val", 8, 0, {},
                                       policy_of(s, data::FeatureCacheUse::kOff));
  ASSERT_EQ(with.size(), without.size());
  ASSERT_GT(with.size(), 0u);
  for (size_t i = 0; i < with.size(); ++i) {
    EXPECT_EQ(with[i].label, without[i].label);
    EXPECT_NEAR(with[i].p1, without[i].p1, 1e-6) << "pair " << i;
  }
}

TEST_F(FeatureCacheTest, StaleHashIsAnErrorNamingTheShardAndBothHashes) {
  const auto dir = copy_shards("featcache_stale");
  auto seed1 = tiny_session(dir, 1);
  const auto r = cache_features(seed1.model, dir, cache_options("f32"));
  auto seed2 = tiny_session(dir, 2);
  const auto policy = policy_of(seed2, data::FeatureCacheUse::kAuto);
  ASSERT_NE(policy.vision_hash, r.vision_hash);
  const auto msg = error_of([&] { first_examples(dir, policy, 1); });
  EXPECT_THAT(msg, HasSubstr(data::list_shards(dir).front()));
  EXPECT_THAT(msg, HasSubstr("stale feature cache: re-run motif cache-features"));
  EXPECT_THAT(msg, HasSubstr(policy.vision_hash));
  EXPECT_THAT(msg, HasSubstr(r.vision_hash));
  EXPECT_THAT(msg, HasSubstr("/features/vision_features"));
  // off ignores the cache; the trainable-tower guard turns auto off and refuses require.
  bool used = true;
  EXPECT_EQ(first_examples(dir, policy_of(seed2, data::FeatureCacheUse::kOff), 2, &used).size(), 2u);
  EXPECT_FALSE(used);
  for (auto& p : seed2.model->vision_model->parameters()) p.set_requires_grad(true);
  EXPECT_EQ(policy_of(seed2, data::FeatureCacheUse::kAuto).use, data::FeatureCacheUse::kOff);
  EXPECT_THAT(error_of([&] { policy_of(seed2, data::FeatureCacheUse::kRequire); }), HasSubstr("vision tower trains"));
}

TEST_F(FeatureCacheTest, MissingOrPartialCacheFollowsThePolicy) {
  const auto dir = copy_shards("featcache_partial");
  auto s = tiny_session(dir);
  const auto shards = data::list_shards(dir);
  ASSERT_GE(shards.size(), 2u);
  EXPECT_THAT(error_of([&] { first_examples(dir, policy_of(s, data::FeatureCacheUse::kRequire), 1); }),
              HasSubstr("no cached vision features (data.use_feature_cache: require"));
  // Cache only the first shard: auto runs the tower for all (all-or-nothing), require is an error.
  const auto only = test::temp_dir("featcache_one");
  fs::copy(shards.front(), only + "/" + fs::path(shards.front()).filename().string());
  cache_features(s.model, only, cache_options("f32"));
  fs::copy(only + "/" + fs::path(shards.front()).filename().string(), shards.front(),
           fs::copy_options::overwrite_existing);
  bool used = true;
  EXPECT_EQ(first_examples(dir, policy_of(s, data::FeatureCacheUse::kAuto), 3, &used).size(), 3u);
  EXPECT_FALSE(used);
  EXPECT_THAT(error_of([&] { first_examples(dir, policy_of(s, data::FeatureCacheUse::kRequire), 1); }),
              HasSubstr(shards[1]));
  // A mixed batch is refused rather than silently built.
  auto a = first_examples(dir, policy_of(s, data::FeatureCacheUse::kOff), 2);
  a[1].vision_features = at::zeros({s.model_config.image_tokens(), s.model_config.vision.hidden_size});
  EXPECT_THAT(error_of([&] { s.builder->build(a); }), HasSubstr("mixes examples"));
  EXPECT_EQ(parse_enum("require", data::kFeatureCacheUses, "x"), data::FeatureCacheUse::kRequire);
  EXPECT_THAT(error_of([&] { parse_enum("on", data::kFeatureCacheUses, "data.use_feature_cache"); }),
              HasSubstr("data.use_feature_cache: expected auto, off or require, got \"on\""));
}

TEST_F(FeatureCacheTest, OlderAndNewerSchemaVersionsAreRefusedWithWhatToDo) {
  const auto dir = copy_shards("featcache_versions");
  const auto shards = data::list_shards(dir);
  {
    data::ShardReader r(shards.front());
    EXPECT_EQ(r.header().schema_version, data::kShardSchemaVersion);
    EXPECT_FALSE(r.features().present);
  }
  // cache-features keeps the version: a shard with features is the same schema.
  auto s = tiny_session(dir);
  cache_features(s.model, dir, cache_options("f32"));
  {
    data::ShardReader r(shards.front());
    EXPECT_EQ(r.header().schema_version, data::kShardSchemaVersion);
    EXPECT_TRUE(r.features().present);
  }
  set_schema_version(shards.front(), data::kOldestReadableShardSchemaVersion - 1);
  auto msg = error_of([&] { data::ShardReader r(shards.front()); });
  EXPECT_THAT(msg, HasSubstr(shards.front()));
  EXPECT_THAT(msg, HasSubstr(fmt::format("schema_version {} but this build reads {} to {}; rebuild",
                                         data::kOldestReadableShardSchemaVersion - 1,
                                         data::kOldestReadableShardSchemaVersion, data::kShardSchemaVersion)));
  set_schema_version(shards.front(), data::kShardSchemaVersion + 1);
  msg = error_of([&] { data::ShardReader r(shards.front()); });
  EXPECT_THAT(msg, HasSubstr(shards.front()));
  EXPECT_THAT(msg, HasSubstr(fmt::format("schema_version {} is newer than this build reads",
                                         data::kShardSchemaVersion + 1)));
}

TEST_F(FeatureCacheTest, TruncatedOrCorruptFeaturesNameFileAndDataset) {
  const auto dir = copy_shards("featcache_corrupt");
  auto s = tiny_session(dir);
  cache_features(s.model, dir, cache_options("f32"));
  const auto shards = data::list_shards(dir);
  ASSERT_GE(shards.size(), 2u);
  // 1. Truncated: one image fewer than the shard has.
  const auto& truncated = shards[0];
  int64_t n = 0;
  data::ShardFeatureInfo info;
  {
    data::ShardReader r(truncated);
    n = r.num_images();
    info = r.features();
  }
  {
    H5::H5File f(truncated, H5F_ACC_RDWR);
    H5::Group g = f.openGroup("features");
    g.unlink("vision_features");
    const hsize_t dims[3] = {static_cast<hsize_t>(n - 1), static_cast<hsize_t>(info.tokens),
                             static_cast<hsize_t>(info.dim)};
    H5::DataSet ds = g.createDataSet("vision_features", H5::PredType::IEEE_F32LE, H5::DataSpace(3, dims));
    data::h5::write_attr(ds, "dtype", info.dtype);
    data::h5::write_attr(ds, "tokens", info.tokens);
    data::h5::write_attr(ds, "dim", info.dim);
    data::h5::write_attr(ds, "vision_hash", info.vision_hash);
    data::h5::write_attr(ds, "source", info.source);
  }
  auto msg = error_of([&] { data::ShardReader r(truncated); });
  EXPECT_THAT(msg, HasSubstr(truncated + ": dataset /features/vision_features"));
  EXPECT_THAT(msg, HasSubstr(fmt::format("expected [{}, {}, {}]", n, info.tokens, info.dim)));
  // 2. Corrupt bytes inside the first chunk: the Fletcher-32 checksum makes the read fail.
  const auto& corrupt = shards[1];
  haddr_t addr = 0;
  hsize_t size = 0;
  {
    H5::H5File f(corrupt, H5F_ACC_RDONLY);
    H5::DataSet ds = f.openDataSet("/features/vision_features");
    hsize_t offset[3];
    unsigned mask = 0;
    H5::DataSpace space = ds.getSpace();
    ASSERT_GE(H5Dget_chunk_info(ds.getId(), space.getId(), 0, offset, &mask, &addr, &size), 0);
    ASSERT_GT(size, 16u);
  }
  {
    std::fstream f(corrupt, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(addr + size / 2));
    const std::string junk(8, '\x5a');
    f.write(junk.data(), static_cast<std::streamsize>(junk.size()));
  }
  data::ShardReader r(corrupt);  // opening checks metadata only
  msg = error_of([&] { r.read_features(0); });
  EXPECT_THAT(msg, HasSubstr(corrupt + ": dataset /features/vision_features: reading image 0 failed"));
  EXPECT_NO_THROW(r.read_features(1)) << "other chunks are intact";
}

TEST_F(FeatureCacheTest, RerunningSkipsCurrentShardsAndRewritesOthers) {
  const auto dir = copy_shards("featcache_idem");
  auto s = tiny_session(dir);
  const auto first = cache_features(s.model, dir, cache_options("f32"));
  const auto shards = data::list_shards(dir);
  std::vector<std::string> bytes;
  for (const auto& p : shards) bytes.push_back(test::read_file(p));
  const auto again = cache_features(s.model, dir, cache_options("f32"));
  EXPECT_EQ(again.shards_written, 0);
  EXPECT_EQ(again.shards_skipped, static_cast<int64_t>(shards.size()));
  EXPECT_EQ(again.images, 0);
  for (size_t i = 0; i < shards.size(); ++i) EXPECT_EQ(test::read_file(shards[i]), bytes[i]) << shards[i] << " changed";
  // --force rewrites with identical features; another dtype replaces the cache.
  auto forced = cache_options("f32");
  forced.force = true;
  EXPECT_EQ(cache_features(s.model, dir, forced).shards_written, static_cast<int64_t>(shards.size()));
  EXPECT_EQ(cache_features(s.model, dir, cache_options("bf16")).shards_written, static_cast<int64_t>(shards.size()));
  data::ShardReader r(shards.front());
  EXPECT_EQ(r.features().dtype, "bf16");
  EXPECT_GT(first.images, 0);
  for (const auto& e : fs::directory_iterator(dir)) {
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << "left behind: " << e.path();
  }
}

TEST_F(FeatureCacheTest, InterruptedRewriteLeavesTheShardUntouched) {
  const auto dir = copy_shards("featcache_crash");
  const auto path = data::list_shards(dir).front();
  const auto before = test::read_file(path);
  {
    data::ShardReader r(path);
    data::ShardFeatureInfo info;
    info.dtype = "f32";
    info.tokens = 4;
    info.dim = 32;
    info.vision_hash = "0123456789abcdef";
    data::ShardFeatureWriter w(path, r.header(), r.num_images(), r.num_pairs(), info);
    EXPECT_FALSE(fs::exists(w.temp_path())) << "the copy is built in memory: nothing is on disk before finish()";
    const std::vector<float> one(4 * 32, 1.f);
    w.write(0, 1, one.data());
    EXPECT_THAT(error_of([&] { w.finish(); }), HasSubstr("image 1 of"));  // not every image written
  }  // destroyed without a successful finish: the copy goes, the shard stays
  EXPECT_EQ(test::read_file(path), before);
  for (const auto& e : fs::directory_iterator(dir)) {
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << "left behind: " << e.path();
  }
  data::ShardReader r(path);
  EXPECT_FALSE(r.features().present);
}

// `motif cache-features` then `motif train` with and without the cache: the per-step losses
// (LoRA dropout on, same seed) agree to 1e-6 and the cached run says it used the cache.
TEST_F(FeatureCacheTest, TrainingWithTheCacheMatchesTrainingWithout) {
  const auto dir = copy_shards("featcache_train");
  const auto root = test::temp_dir("featcache_runs");
  const auto sets = fmt::format("--set tokenizer={} --set data.shards={} --set train.threads=1",
                                test::fixture("hf-tiny/tokenizer/tokenizer.model"), dir);
  std::string log;
  ASSERT_EQ(test::run_command(fmt::format("{} cache-features --shards {} --config {}/configs/tiny.yaml {} --batch 8",
                                          test::motif_binary(), dir, test::repo_root(), sets),
                              &log),
            0)
      << log;
  EXPECT_THAT(log, HasSubstr("summary: images "));
  EXPECT_THAT(log, HasSubstr("images/s"));
  ASSERT_EQ(test::run_command(fmt::format("{} cache-features --shards {} --config {}/configs/tiny.yaml {}",
                                          test::motif_binary(), dir, test::repo_root(), sets),
                              &log),
            0)
      << log;
  EXPECT_THAT(log, HasSubstr("shards_written 0"));
  auto train = [&](const std::string& run, const std::string& use) {
    std::string out;
    EXPECT_EQ(test::run_command(fmt::format("{} train --config {}/configs/tiny.yaml {} --set train.max_steps=6 "
                                            "--set train.log_every=1 --set checkpoint.every_steps=0 "
                                            "--set eval.max_items=8 --set data.use_feature_cache={} --out {}",
                                            test::motif_binary(), test::repo_root(), sets, use, run),
                                &out),
              0)
        << out;
    return out;
  };
  const auto log_cached = train(root + "/cached", "require");
  const auto log_plain = train(root + "/plain", "off");
  EXPECT_THAT(log_cached, HasSubstr("using cached vision features"));
  EXPECT_THAT(log_plain, ::testing::Not(HasSubstr("using cached vision features")));
  auto losses = [](const std::string& run) {
    std::vector<double> out;
    std::ifstream in(run + "/metrics.jsonl");
    std::string line;
    while (std::getline(in, line)) {
      const auto j = nlohmann::json::parse(line);
      if (j.contains("loss")) out.push_back(j.at("loss").get<double>());
    }
    return out;
  };
  const auto a = losses(root + "/cached"), b = losses(root + "/plain");
  ASSERT_EQ(a.size(), 6u);
  ASSERT_EQ(b.size(), 6u);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-6) << "step " << i + 1;
}

}  // namespace
}  // namespace motif::train
