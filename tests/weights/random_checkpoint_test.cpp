// motif init's checkpoints (weights/random_checkpoint.h): the tensors of a real release, HF's
// sharding and index, values that depend on seed and name only, the stated initialisation rule,
// and a 32-layer model that stays finite in bf16.
#include "weights/random_checkpoint.h"

#include <gmock/gmock.h>
#include <torch/torch.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/error.h"
#include "tests/support/test_support.h"
#include "weights/checkpoint.h"
#include "weights/safetensors.h"
#include "weights/tensor_source.h"

namespace motif::weights {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

int64_t parameters_of(const std::vector<ReleaseTensor>& tensors) {
  int64_t n = 0;
  for (const auto& t : tensors) {
    int64_t k = 1;
    for (const int64_t d : t.shape) k *= d;
    n += k;
  }
  return n;
}

model::LlavaConfig tiny() { return model::load_config(test::repo_root() + "/configs/models/tiny.yaml"); }

OutputTarget target(const std::string& dir) { return {dir, OutputKind::kCheckpoint, {}, false}; }

TEST(RandomCheckpoint, A7bReleaseHoldsTheSpecsParameterCount) {
  const auto config = model::load_config(test::repo_root() + "/configs/llava-1.5-7b.yaml");
  EXPECT_EQ(parameters_of(release_tensors(config)), 7'062'902'784);  // vocab 32000, the whole tower
  const auto hf = llava_hf_release_config(config);
  EXPECT_EQ(hf.text.vocab_size, 32064);
  EXPECT_EQ(hf.image_token_index, 32000);
  EXPECT_EQ(hf.pad_token_id, 32001);
  EXPECT_EQ(parameters_of(release_tensors(hf)), 7'062'902'784 + 524'288);  // two 64 × 4096 more rows
  // A llava-hf config keeps its vocabulary.
  EXPECT_EQ(llava_hf_release_config(hf).text.vocab_size, 32064);
  const auto names = release_tensors(hf);
  const auto has = [&](const std::string& n) {
    return std::any_of(names.begin(), names.end(), [&](const ReleaseTensor& t) { return t.name == n; });
  };
  EXPECT_TRUE(has("vision_tower.vision_model.encoder.layers.23.mlp.fc2.weight"));
  EXPECT_TRUE(has("vision_tower.vision_model.post_layernorm.bias"));
  EXPECT_TRUE(has("multi_modal_projector.linear_2.weight"));
  EXPECT_TRUE(has("language_model.lm_head.weight"));
}

TEST(RandomCheckpoint, ShardsLikeHfAndLoadsStrictly) {
  const auto dir = test::temp_dir("init-sharded");
  RandomCheckpointOptions o;
  o.dtype = at::kFloat;
  o.seed = 7;
  o.shard_bytes = 64 * 1000;
  const auto summary = write_random_checkpoint(tiny(), target(dir + "/ckpt"), o);
  ASSERT_GE(summary.files.size(), 3u);
  EXPECT_EQ(summary.files.front(), fmt::format("model-00001-of-{:05d}.safetensors", summary.files.size()));
  const auto index = nlohmann::json::parse(read_text_file(dir + "/ckpt/model.safetensors.index.json"));
  EXPECT_EQ(index["metadata"]["total_size"].get<uint64_t>(), summary.bytes);
  EXPECT_EQ(static_cast<int64_t>(index["weight_map"].size()), summary.tensors);
  for (const auto& file : summary.files) {  // over the limit only as a lone tensor larger than it
    const auto shard = SafetensorsFile::open(dir + "/ckpt/" + file);
    uint64_t bytes = 0;
    for (const auto& [name, info] : shard->tensors()) bytes += info.end - info.begin;
    EXPECT_TRUE(bytes <= o.shard_bytes || shard->tensors().size() == 1) << file << ": " << bytes << " bytes";
  }
  auto loaded = load_model({dir + "/ckpt", "", "", at::kFloat});
  EXPECT_EQ(loaded.config.text.vocab_size, tiny().text.vocab_size);
  EXPECT_EQ(loaded.report.loaded + static_cast<int64_t>(loaded.report.skipped.size()), summary.tensors);
  const auto counts = count_parameters(loaded.model);  // without the unused last layer, post_layernorm
  EXPECT_EQ(summary.parameters, counts.total() - counts.vision + full_vision_tower_parameters(loaded.config.vision));
  // One shard: model.safetensors and no index.
  o.shard_bytes = 5'000'000'000;
  const auto single = write_random_checkpoint(tiny(), target(dir + "/single"), o);
  EXPECT_EQ(single.files, std::vector<std::string>{"model.safetensors"});
  EXPECT_FALSE(fs::exists(dir + "/single/model.safetensors.index.json"));
}

TEST(RandomCheckpoint, ValuesDependOnSeedAndNameOnly) {
  const auto dir = test::temp_dir("init-values");
  RandomCheckpointOptions o;
  o.seed = 3;
  o.shard_bytes = 50 * 1000;
  write_random_checkpoint(tiny(), target(dir + "/many"), o);
  o.shard_bytes = 5'000'000'000;
  write_random_checkpoint(tiny(), target(dir + "/one"), o);
  o.seed = 4;
  write_random_checkpoint(tiny(), target(dir + "/other"), o);
  const auto many = open_tensor_source(dir + "/many"), one = open_tensor_source(dir + "/one"),
             other = open_tensor_source(dir + "/other");
  ASSERT_EQ(many->names(), one->names());
  int differ = 0;
  for (const auto& name : one->names()) {
    EXPECT_TRUE(at::equal(many->get(name), one->get(name))) << name;
    EXPECT_EQ(one->dtype(name), "BF16") << name;
    differ += !at::equal(one->get(name), other->get(name));
  }
  EXPECT_GT(differ, static_cast<int>(one->names().size()) / 2) << "another seed, other values";
  EXPECT_EQ(test::read_file(dir + "/one/model.safetensors"), [&] {
    write_random_checkpoint(tiny(), target(dir + "/again"), {at::kBFloat16, 3, 5'000'000'000});
    return test::read_file(dir + "/again/model.safetensors");
  }()) << "the same seed writes the same bytes";
}

TEST(RandomCheckpoint, FollowsTheStatedInitialisationRule) {
  auto config = tiny();
  config.text.num_hidden_layers = 8;
  const auto draw = [&](const std::string& name, std::vector<int64_t> shape) {
    return init_tensor({name, std::move(shape)}, config, 11, at::kFloat);
  };
  const auto q = draw("language_model.model.layers.0.self_attn.q_proj.weight", {256, 256});
  EXPECT_NEAR(q.std().item<double>(), 0.02, 0.001);
  EXPECT_NEAR(q.mean().item<double>(), 0.0, 0.001);
  const auto o = draw("language_model.model.layers.0.self_attn.o_proj.weight", {256, 256});
  EXPECT_NEAR(o.std().item<double>(), 0.02 / 4.0, 0.0003);  // 0.02 / sqrt(2 · 8)
  const auto fc2 = draw("vision_tower.vision_model.encoder.layers.0.mlp.fc2.weight", {256, 256});
  EXPECT_NEAR(fc2.std().item<double>(), 0.02 / 2.0, 0.0005);  // 0.02 / sqrt(2 · 2)
  EXPECT_TRUE(at::equal(draw("language_model.model.norm.weight", {64}), at::ones({64})));
  EXPECT_TRUE(at::equal(draw("vision_tower.vision_model.pre_layrnorm.bias", {32}), at::zeros({32})));
  EXPECT_TRUE(at::equal(draw("multi_modal_projector.linear_1.bias", {64}), at::zeros({64})));
  EXPECT_FALSE(at::equal(q, draw("language_model.model.layers.1.self_attn.q_proj.weight", {256, 256})));
}

// 32 decoder layers in bf16, as at 7B depth: the residual stream stays finite and of sane size.
TEST(RandomCheckpoint, ThirtyTwoLayersStayFiniteInBf16) {
  auto config = tiny();
  config.text.num_hidden_layers = 32;
  config.text.hidden_size = 256;
  config.text.intermediate_size = 688;
  config.vision.num_hidden_layers = 24;
  config.name = "tiny-32-layers";
  const auto dir = test::temp_dir("init-deep");
  write_random_checkpoint(config, target(dir + "/ckpt"), {at::kBFloat16, 1, 5'000'000'000});
  auto loaded = load_model({dir + "/ckpt", "", "", at::kBFloat16});
  at::NoGradGuard no_grad;
  const int64_t L = 24;
  auto ids = at::randint(0, 500, {1, L}, at::kLong);
  ids[0][3] = config.image_token_index;
  model::Taps taps;
  model::ForwardOptions options;
  options.taps = &taps;
  const auto out = loaded.model->forward(
      {ids, at::ones({1, L}, at::kLong), {}, at::randn({1, 3, 28, 28}).to(at::kBFloat16), {}}, options);
  ASSERT_TRUE(out.logits.defined());
  EXPECT_TRUE(at::isfinite(out.logits.to(at::kFloat)).all().item<bool>());
  const auto last = taps.at("decoder_layer_31_output").to(at::kFloat);
  const double rms = last.pow(2).mean().sqrt().item<double>();
  EXPECT_GT(rms, 0.01);
  EXPECT_LT(rms, 10.0);
  const double logit_std = out.logits.to(at::kFloat).std().item<double>();
  EXPECT_GT(logit_std, 0.1);
  EXPECT_LT(logit_std, 10.0);
}

}  // namespace
}  // namespace motif::weights
