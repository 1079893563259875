// Loader strictness: every problem is reported at once and names the file and the tensor.
#include <gmock/gmock.h>
#include <torch/torch.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "tests/support/test_support.h"
#include "weights/checkpoint.h"
#include "weights/safetensors.h"
#include "weights/tensor_source.h"
#include "weights/weight_loader.h"

namespace motif::weights {
namespace {
using ::testing::HasSubstr;
using ::testing::Not;

std::vector<std::pair<std::string, at::Tensor>> fixture_tensors() {
  auto f = SafetensorsFile::open(test::fixture("hf-tiny/model.safetensors"));
  std::vector<std::pair<std::string, at::Tensor>> out;
  for (const auto& [name, info] : f->tensors()) out.emplace_back(name, f->tensor(name).clone());
  return out;
}

std::string load_error(const std::string& path) {
  auto config = model::load_hf_config(test::fixture("hf-tiny/config.json"));
  model::Llava model(config, at::TensorOptions().dtype(at::kFloat));
  try {
    load_weights(*model, config, *open_tensor_source(path));
  } catch (const WeightError& e) {
    return e.what();
  }
  return "<loaded without error>";
}

TEST(WeightLoader, ReportsMissingWrongShapeAndUnexpectedTogether) {
  auto tensors = fixture_tensors();
  const std::string dropped = "language_model.model.layers.1.mlp.up_proj.weight";
  const std::string reshaped = "multi_modal_projector.linear_2.weight";
  std::vector<std::pair<std::string, at::Tensor>> edited;
  for (auto& [n, t] : tensors) {
    if (n == dropped) continue;
    edited.emplace_back(n, n == reshaped ? t.slice(0, 0, 10).contiguous() : t);
  }
  edited.emplace_back("language_model.model.layers.7.self_attn.q_proj.weight", torch::zeros({2, 2}));
  const auto dir = test::temp_dir("loader");
  const auto path = dir + "/broken.safetensors";
  write_safetensors(path, edited);
  const auto msg = load_error(path);
  EXPECT_THAT(msg, HasSubstr(path));
  EXPECT_THAT(msg, HasSubstr("1 missing tensor(s)"));
  EXPECT_THAT(msg, HasSubstr(dropped));
  EXPECT_THAT(msg, HasSubstr("wrong shape"));
  EXPECT_THAT(msg, HasSubstr(reshaped + " (from " + path + "): expected [64, 64], got [10, 64]"));
  EXPECT_THAT(msg, HasSubstr("unexpected"));
  EXPECT_THAT(msg, HasSubstr("layers.7.self_attn.q_proj.weight"));
}

TEST(WeightLoader, TruncatedShardNamesTheShard) {
  const auto dir = test::temp_dir("loader");
  std::filesystem::copy(test::fixture("hf-tiny/sharded-hf"), dir + "/sharded");
  const auto shard = dir + "/sharded/model-00002-of-00002.safetensors";
  std::filesystem::resize_file(shard, std::filesystem::file_size(shard) - 64);
  const auto msg = load_error(dir + "/sharded");
  EXPECT_THAT(msg, HasSubstr(shard));
  EXPECT_THAT(msg, HasSubstr("truncated"));
}

// An index names shards beside itself only: a path in weight_map could open any file.
TEST(WeightLoader, IndexEntriesOutsideTheFolderAreRefused) {
  const auto dir = test::temp_dir("loader");
  std::filesystem::copy(test::fixture("hf-tiny/sharded-hf"), dir + "/sharded");
  const auto index = dir + "/sharded/model.safetensors.index.json";
  const auto original = nlohmann::json::parse(test::read_file(index));
  for (const nlohmann::json& entry : {nlohmann::json("../../../etc/passwd"), nlohmann::json("/etc/passwd"),
                                      nlohmann::json("sub/model.safetensors"), nlohmann::json(7)}) {
    auto j = original;
    j["weight_map"].begin().value() = entry;
    std::ofstream(index, std::ios::trunc) << j.dump();
    const auto msg = load_error(dir + "/sharded");
    EXPECT_THAT(msg, HasSubstr(index)) << entry;
    EXPECT_THAT(msg, HasSubstr("expected the file name of a shard beside the index")) << entry;
    EXPECT_THAT(msg, Not(HasSubstr("root:"))) << "the file's bytes are never echoed";
  }
}

TEST(WeightLoader, MissingShardAndCorruptPickleAreNamed) {
  const auto dir = test::temp_dir("loader");
  std::filesystem::copy(test::fixture("hf-tiny/original-bin"), dir + "/bin");
  std::filesystem::remove(dir + "/bin/pytorch_model-00002-of-00002.bin");
  EXPECT_THAT(load_error(dir + "/bin"), HasSubstr("pytorch_model-00002-of-00002.bin which does not exist"));
  std::ofstream(dir + "/bin/pytorch_model-00002-of-00002.bin") << "not a zip";
  EXPECT_THAT(load_error(dir + "/bin"), HasSubstr(dir + "/bin/pytorch_model-00002-of-00002.bin: not a readable torch.save file"));
}

TEST(WeightLoader, SeparateVisionCheckpointCompletesOriginalLayout) {
  // liuhaotian/llava-v1.5-7b ships without the tower; it comes from a CLIP file (vision_model.*).
  auto f = SafetensorsFile::open(test::fixture("hf-tiny/model_original_layout.safetensors"));
  std::vector<std::pair<std::string, at::Tensor>> llm, clip;
  const std::string tower = "model.vision_tower.vision_tower.";
  for (const auto& [name, info] : f->tensors()) {
    if (name.rfind(tower, 0) == 0) clip.emplace_back(name.substr(tower.size()), f->tensor(name));
    else llm.emplace_back(name, f->tensor(name));
  }
  clip.emplace_back("text_model.embeddings.token_embedding.weight", torch::zeros({3, 2}));
  clip.emplace_back("logit_scale", torch::tensor(1.0f));
  const auto dir = test::temp_dir("loader");
  write_safetensors(dir + "/llava.safetensors", llm);
  write_safetensors(dir + "/clip.safetensors", clip);
  EXPECT_THAT(load_error(dir + "/llava.safetensors"), HasSubstr("--vision"));
  ModelSpec spec;
  spec.weights = dir + "/llava.safetensors";
  spec.config = test::fixture("hf-tiny/config.json");
  spec.vision = dir + "/clip.safetensors";
  auto loaded = load_model(spec);
  EXPECT_EQ(loaded.report.layout, Layout::kOriginalLlava);
  // Skipped knowingly: CLIP's last layer, post_layernorm, the text tower.
  EXPECT_TRUE(std::count(loaded.report.skipped.begin(), loaded.report.skipped.end(), "logit_scale"));
  EXPECT_TRUE(std::count(loaded.report.skipped.begin(), loaded.report.skipped.end(),
                         "vision_model.encoder.layers.1.mlp.fc1.weight"));
}

TEST(ParamCounts, Llava7bFromShapesMatchesSpec) {
  // spec §9.1: vision 303,507,456 (290,909,184 used), projector 20,979,712,
  // LLM 6,738,415,616, total 7,062,902,784 — built on the meta device, nothing allocated.
  auto config = model::load_config("llava-1.5-7b");
  model::Llava meta(config, at::TensorOptions().dtype(at::kFloat).device(at::kMeta));
  const auto c = count_parameters(meta);
  EXPECT_EQ(c.vision, 290909184);
  EXPECT_EQ(c.projector, 20979712);
  EXPECT_EQ(c.language, 6738415616);
  EXPECT_EQ(full_vision_tower_parameters(config.vision), 303507456);
  EXPECT_EQ(full_vision_tower_parameters(config.vision) + c.projector + c.language, 7062902784);
}

TEST(ParamCounts, InspectCommandPrintsTheTotal) {
  std::string out;
  ASSERT_EQ(test::run_command(test::motif_binary() + " inspect --config llava-1.5-7b", &out), 0) << out;
  EXPECT_THAT(out, HasSubstr("7062902784"));
  EXPECT_THAT(out, HasSubstr("20979712"));
}

}  // namespace
}  // namespace motif::weights
