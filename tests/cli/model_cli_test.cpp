// The command-line surface other tools rely on: forward, convert, inspect.
#include <gmock/gmock.h>
#include <fmt/format.h>
#include <torch/torch.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "tests/support/test_support.h"
#include "weights/safetensors.h"

namespace motif {
namespace {
using ::testing::HasSubstr;

at::Tensor real_rows(const at::Tensor& t, const at::Tensor& mask) { return t.index({mask.to(at::kBool)}); }

void expect_forward_matches_golden(const std::string& model_arg) {
  const auto dir = test::temp_dir("cli");
  const auto out_path = dir + "/out.safetensors";
  std::string log;
  const auto cmd = fmt::format("{} forward --model {} --inputs {} --out {}", test::motif_binary(),
                               model_arg, test::fixture("hf-tiny/inputs.safetensors"), out_path);
  ASSERT_EQ(test::run_command(cmd, &log), 0) << log;
  auto out = weights::SafetensorsFile::open(out_path);
  auto golden = weights::SafetensorsFile::open(test::fixture("hf-tiny/golden.safetensors"));
  const auto mask = golden->tensor("merged_attention_mask");
  EXPECT_EQ(out->info("logits").dtype, "F32");
  EXPECT_TRUE(test::all_close("logits", real_rows(out->tensor("logits"), mask),
                              real_rows(golden->tensor("logits"), mask), 1e-4));
  EXPECT_TRUE(test::all_close("image_features", out->tensor("image_features"),
                              golden->tensor("image_features"), 1e-5));
  EXPECT_TRUE(test::all_close("vision_selected_features", out->tensor("vision_selected_features"),
                              golden->tensor("vision_selected_features"), 1e-5));
  EXPECT_TRUE(test::rel_close("loss", out->tensor("loss"), golden->tensor("loss"), 1e-4));
}

TEST(Cli, ForwardOnFixtureFolderMatchesGolden) {
  expect_forward_matches_golden(test::fixture("hf-tiny"));
}

TEST(Cli, ForwardWithExplicitConfigOnOriginalBin) {
  expect_forward_matches_golden(test::fixture("hf-tiny/original-bin") + " --config " +
                                test::fixture("hf-tiny/config.json"));
}

TEST(Cli, ConvertThenForwardMatchesGolden) {
  const auto dir = test::temp_dir("cli");
  std::string log;
  const auto cmd = fmt::format("{} convert --in {} --config {} --out {}/converted --dtype f32",
                               test::motif_binary(), test::fixture("hf-tiny/original-bin"),
                               test::fixture("hf-tiny/config.json"), dir);
  ASSERT_EQ(test::run_command(cmd, &log), 0) << log;
  expect_forward_matches_golden(dir + "/converted");
  // bf16 conversion stores BF16 tensors.
  ASSERT_EQ(test::run_command(fmt::format("{} convert --in {} --out {}/bf16 --dtype bf16", test::motif_binary(),
                                          test::fixture("hf-tiny"), dir), &log), 0) << log;
  auto f = weights::SafetensorsFile::open(dir + "/bf16/model.safetensors");
  EXPECT_EQ(f->info("language_model.lm_head.weight").dtype, "BF16");
}

// motif init at the command line: a sharded llava-hf release that inspect, convert and forward load;
// the same seed gives the same tensors whatever the shard size.
TEST(Cli, InitWritesAShardedReleaseThatEveryCommandLoads) {
  const auto dir = test::temp_dir("cli-init");
  std::string log;
  const auto m = test::motif_binary();
  ASSERT_EQ(test::run_command(fmt::format("{} init --config tiny --out {}/init --seed 5 --shard-size 64KB", m, dir), &log), 0)
      << log;
  EXPECT_THAT(log, HasSubstr("/8 files, "));
  EXPECT_THAT(log, HasSubstr("ETA"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/init/model.safetensors.index.json"));
  ASSERT_EQ(test::run_command(fmt::format("{} inspect {}/init", m, dir), &log), 0) << log;
  EXPECT_THAT(log, HasSubstr("206784"));
  ASSERT_EQ(test::run_command(fmt::format("{} convert --in {}/init --out {}/converted --dtype bf16", m, dir, dir), &log), 0)
      << log;
  // Replaced as its own kind, now in one shard: the converted model is the same.
  ASSERT_EQ(test::run_command(fmt::format("{} init --config tiny --out {}/init --seed 5 --dtype bf16", m, dir), &log), 0)
      << log;
  EXPECT_FALSE(std::filesystem::exists(dir + "/init/model.safetensors.index.json"));
  ASSERT_EQ(test::run_command(fmt::format("{} convert --in {}/init --out {}/converted-1 --dtype bf16", m, dir, dir), &log), 0)
      << log;
  EXPECT_TRUE(test::read_file(dir + "/converted/model.safetensors") == test::read_file(dir + "/converted-1/model.safetensors"));
  ASSERT_EQ(test::run_command(fmt::format("{} forward --model {}/init --inputs {} --out {}/fwd.safetensors", m, dir,
                                          test::fixture("hf-tiny/inputs.safetensors"), dir), &log), 0)
      << log;
}

// --layout original: liuhaotian's names in the shards, the tower in its own CLIP file; read back
// with --vision and --config it is the same model as the llava-hf layout of the same seed.
TEST(Cli, InitOriginalLayoutIsTheSameModelUnderLiuhaotiansNames) {
  const auto dir = test::temp_dir("cli-init-original");
  std::string log;
  const auto m = test::motif_binary();
  ASSERT_EQ(test::run_command(fmt::format("{} init --config tiny --out {}/orig --seed 5 --layout original "
                                          "--shard-size 64KB", m, dir), &log), 0) << log;
  const auto index = nlohmann::json::parse(test::read_file(dir + "/orig/model.safetensors.index.json"));
  ASSERT_GT(index.at("weight_map").size(), 0u);
  for (const auto& [name, file] : index.at("weight_map").items()) {
    EXPECT_TRUE(name.rfind("model.", 0) == 0 || name.rfind("lm_head.", 0) == 0) << name;
    EXPECT_EQ(name.find("vision"), std::string::npos) << name;
  }
  EXPECT_TRUE(index.at("weight_map").contains("model.mm_projector.0.weight"));
  auto clip = weights::SafetensorsFile::open(dir + "/orig/clip-vision/model.safetensors");
  EXPECT_TRUE(clip->contains("vision_model.post_layernorm.weight"));
  for (const auto& item : clip->tensors()) EXPECT_EQ(item.first.rfind("vision_model.", 0), 0u) << item.first;
  const auto config = nlohmann::json::parse(test::read_file(dir + "/orig/config.json"));
  EXPECT_EQ(config.at("architectures")[0], "LlavaLlamaForCausalLM");
  EXPECT_EQ(config.at("mm_projector_type"), "mlp2x_gelu");
  // liuhaotian's config.json does not describe the tower: the message says what to pass.
  EXPECT_NE(test::run_command(fmt::format("{} convert --in {}/orig --out {}/c-orig --dtype bf16", m, dir, dir), &log), 0);
  EXPECT_THAT(log, HasSubstr("pass --config"));
  ASSERT_EQ(test::run_command(fmt::format("{} convert --in {}/orig --vision {}/orig/clip-vision/model.safetensors "
                                          "--config tiny --out {}/c-orig --dtype bf16", m, dir, dir, dir), &log), 0) << log;
  EXPECT_THAT(log, HasSubstr("original"));
  ASSERT_EQ(test::run_command(fmt::format("{} init --config tiny --out {}/hf --seed 5", m, dir), &log), 0) << log;
  ASSERT_EQ(test::run_command(fmt::format("{} convert --in {}/hf --out {}/c-hf --dtype bf16", m, dir, dir), &log), 0) << log;
  auto from_original = weights::SafetensorsFile::open(dir + "/c-orig/model.safetensors");
  auto from_hf = weights::SafetensorsFile::open(dir + "/c-hf/model.safetensors");
  ASSERT_EQ(from_original->tensors().size(), from_hf->tensors().size());
  for (const auto& item : from_hf->tensors()) {
    ASSERT_TRUE(from_original->contains(item.first)) << item.first;
    EXPECT_TRUE(at::equal(from_original->tensor(item.first), from_hf->tensor(item.first))) << item.first;
  }
  EXPECT_NE(test::run_command(fmt::format("{} init --config tiny --out {}/x --layout sideways", m, dir), &log), 0);
  EXPECT_THAT(log, HasSubstr("expected llava-hf or original"));
}

// common/output_policy.h at the command line: a checkpoint replaces its own kind only, never its
// own input, never a folder of the user's; --force for the last, and the message says so.
TEST(Cli, ConvertNeverDestroysWhatItDidNotWrite) {
  const auto dir = test::temp_dir("cli");
  const auto convert = [&](const std::string& in, const std::string& out, const std::string& extra = "") {
    std::string log;
    const int code = test::run_command(
        fmt::format("{} convert --in {} --out {} --dtype f32 {}", test::motif_binary(), in, out, extra), &log);
    return std::make_pair(code, log);
  };
  ASSERT_EQ(convert(test::fixture("hf-tiny"), dir + "/ckpt").first, 0);
  const auto weights = test::read_file(dir + "/ckpt/model.safetensors");
  // Its own source, with or without --force.
  for (const std::string extra : {"", "--force"}) {
    const auto [code, log] = convert(dir + "/ckpt", dir + "/ckpt", extra);
    EXPECT_EQ(code, 2) << log;
    EXPECT_THAT(log, HasSubstr("an input of this command"));
  }
  EXPECT_TRUE(test::read_file(dir + "/ckpt/model.safetensors") == weights);
  // Its own kind again: replaced; the folder holds nothing else afterwards.
  EXPECT_EQ(convert(test::fixture("hf-tiny"), dir + "/ckpt/").first, 0);
  // A user's folder, or a user's file put into the checkpoint folder.
  std::filesystem::create_directories(dir + "/photos");
  { std::ofstream(dir + "/photos/cat.png") << "cat"; }
  { std::ofstream(dir + "/ckpt/README.txt") << "notes"; }
  for (const auto* target : {"/photos", "/ckpt"}) {
    const auto [code, log] = convert(test::fixture("hf-tiny"), dir + target);
    EXPECT_EQ(code, 2) << log;
    EXPECT_THAT(log, HasSubstr("--force"));
  }
  EXPECT_EQ(test::read_file(dir + "/photos/cat.png"), "cat");
  EXPECT_EQ(test::read_file(dir + "/ckpt/README.txt"), "notes");
  EXPECT_EQ(convert(test::fixture("hf-tiny"), dir + "/photos", "--force").first, 0);
  EXPECT_FALSE(std::filesystem::exists(dir + "/photos/cat.png"));
  // The working directory is refused even with --force.
  std::string log;
  EXPECT_EQ(test::run_command(fmt::format("cd {}/photos && {} convert --in {} --out . --dtype f32 --force", dir,
                                          test::motif_binary(), test::fixture("hf-tiny")), &log), 2) << log;
  EXPECT_THAT(log, HasSubstr("the working directory"));
}

TEST(Cli, BadInputsGiveClearErrorsAndNonZeroExit) {
  const auto dir = test::temp_dir("cli");
  std::string log;
  EXPECT_NE(test::run_command(fmt::format("{} forward --model {}/nope --inputs x --out y", test::motif_binary(), dir), &log), 0);
  EXPECT_THAT(log, HasSubstr("nope"));
  weights::write_safetensors(dir + "/in.safetensors", {{"input_ids", torch::ones({1, 3}, torch::kLong)}});
  EXPECT_NE(test::run_command(fmt::format("{} forward --model {} --inputs {}/in.safetensors --out {}/o.safetensors",
                                          test::motif_binary(), test::fixture("hf-tiny"), dir, dir), &log), 0);
  EXPECT_THAT(log, HasSubstr("missing tensor \"attention_mask\""));
  EXPECT_FALSE(std::filesystem::exists(dir + "/o.safetensors"));
}

}  // namespace
}  // namespace motif
