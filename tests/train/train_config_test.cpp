// load_train_config: strict keys and types with file:line:col, --set overrides, the YAML round trip
// of the resolved config, and `motif train` exiting 2 on a config error.
#include <fmt/format.h>
#include <gmock/gmock.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "common/error.h"
#include "tests/support/test_support.h"
#include "train/train_config.h"

namespace motif::train {
namespace {
using ::testing::HasSubstr;

// A valid config; every test appends or edits a line or two. Line numbers below count from 1.
constexpr const char* kBase =
    "model: {preset: tiny, init_seed: 1}\n"             // 1
    "tokenizer: tok.model\n"                              // 2
    "optim:\n"                                            // 3
    "  lr: 1.0e-3\n"                                      // 4
    "  projector_lr: 1.0e-3\n"                            // 5
    "data: {shards: shards}\n"                            // 6
    "train:\n"                                            // 7
    "  batch_size: 8\n"                                   // 8
    "  max_steps: 30\n"                                   // 9
    "  seed: 3\n"                                         // 10
    "checkpoint: {every_steps: 10, keep_last: 2}\n";      // 11

struct TrainConfigTest : ::testing::Test {
  std::string dir = test::temp_dir("train_config");

  std::string write(const std::string& name, const std::string& text) {
    const auto path = dir + "/" + name;
    std::ofstream(path) << text;
    return path;
  }
  // The ConfigError message of loading `path`; fails the test when it loads.
  std::string error_of(const std::string& path, const std::vector<std::string>& overrides = {}) {
    try {
      load_train_config(path, overrides);
    } catch (const ConfigError& e) {
      return e.what();
    }
    ADD_FAILURE() << path << " loaded without an error";
    return "";
  }
};

TEST_F(TrainConfigTest, BaseConfigLoads) {
  const auto c = load_train_config(write("ok.yaml", kBase));
  EXPECT_EQ(c.model.preset, "tiny");
  EXPECT_EQ(c.train.max_steps, 30);
  EXPECT_EQ(c.train.seed, 3u);
  EXPECT_EQ(c.checkpoint.every_steps, 10);
  EXPECT_EQ(c.checkpoint.keep_last, 2);
  EXPECT_DOUBLE_EQ(c.optim.lr, 1e-3);
}

TEST_F(TrainConfigTest, UnknownKeyNamesFileLineColumnAndDottedKey) {
  const auto path = write("unknown.yaml", std::string(kBase) + "train2: 1\n");
  EXPECT_THAT(error_of(path), HasSubstr(path + ":12:1: train2: unknown key"));

  // Nested: line 9 "  max_steps: 30" becomes "  max_stepz: 30" (column 3).
  std::string text = kBase;
  text.replace(text.find("max_steps"), 9, "max_stepz");
  const auto nested = write("nested.yaml", text);
  const auto msg = error_of(nested);
  EXPECT_THAT(msg, HasSubstr(nested + ":9:3"));
  EXPECT_THAT(msg, HasSubstr("train.max_stepz"));
  EXPECT_THAT(msg, HasSubstr("unknown key"));
}

TEST_F(TrainConfigTest, WrongTypeNamesKeyAndExpectedType) {
  std::string text = kBase;
  text.replace(text.find("lr: 1.0e-3"), 10, "lr: fast");
  const auto path = write("type.yaml", text);
  const auto msg = error_of(path);
  EXPECT_THAT(msg, HasSubstr(path + ":4:7"));
  EXPECT_THAT(msg, HasSubstr("optim.lr"));
  EXPECT_THAT(msg, HasSubstr("expected a number"));
  EXPECT_THAT(msg, HasSubstr("\"fast\""));
  // The same mistake via --set is reported with the key too.
  EXPECT_THAT(error_of(write("ok.yaml", kBase), {"train.max_steps=many"}),
              HasSubstr("train.max_steps: expected an integer"));
}

TEST_F(TrainConfigTest, SetOverridesAreApplied) {
  const auto path = write("ok.yaml", kBase);
  const auto c = load_train_config(path, {"train.max_steps=7", "train.seed=11", "checkpoint.every_steps=4",
                                          "optim.lr=0.5", "schedule.name=constant", "output.dir=/tmp/x"});
  EXPECT_EQ(c.train.max_steps, 7);
  EXPECT_EQ(c.train.seed, 11u);
  EXPECT_EQ(c.checkpoint.every_steps, 4);
  EXPECT_DOUBLE_EQ(c.optim.lr, 0.5);
  EXPECT_EQ(c.schedule.name, ScheduleKind::kConstant);
  EXPECT_EQ(c.output_dir, "/tmp/x");
  // Untouched keys keep the file's values.
  EXPECT_EQ(c.train.batch_size, 8);
  EXPECT_EQ(c.checkpoint.keep_last, 2);
  // An override of an unknown key is as strict as the file.
  EXPECT_THAT(error_of(path, {"train.max_stepz=7"}), HasSubstr("train.max_stepz: unknown key"));
  EXPECT_THAT(error_of(path, {"train.max_steps"}), HasSubstr("expected key.sub=value"));
}

// A config's paths mean the same from any working directory: the file's values resolve against its
// folder (or paths.root), command-line values against the working directory.
TEST_F(TrainConfigTest, PathsResolveAgainstTheConfigFolderOrPathsRoot) {
  namespace fs = std::filesystem;
  fs::create_directories(dir + "/exp");
  const auto path = write("exp/run.yaml", kBase);
  const auto c = load_train_config(path);
  EXPECT_EQ(c.data.shards, dir + "/exp/shards");
  EXPECT_EQ(c.tokenizer, dir + "/exp/tok.model");
  EXPECT_EQ(c.output_dir, dir + "/exp/runs/default");
  const auto rooted = load_train_config(write("exp/rooted.yaml", std::string(kBase) + "paths: {root: ..}\n"));
  EXPECT_EQ(rooted.data.shards, dir + "/shards");
  // --set and --out values are what the user typed in the shell: the working directory's.
  const auto given = load_train_config(path, {"data.shards=elsewhere/s", "output.dir=/abs/run"});
  EXPECT_EQ(given.data.shards, (fs::current_path() / "elsewhere/s").string());
  EXPECT_EQ(given.output_dir, "/abs/run");
  const auto parent = load_train_config(path, {"data={shards: p, train_split: train}"});
  EXPECT_EQ(parent.data.shards, (fs::current_path() / "p").string());
  // A shipped file named as in configs/ (here: from a config outside the repository) is found there.
  std::string shipped = kBase;
  shipped.replace(shipped.find("tok.model"), 9, "configs/tokenizers/tiny-512.model");
  const auto found = load_train_config(write("exp/shipped.yaml", shipped));
  EXPECT_TRUE(fs::exists(found.tokenizer)) << found.tokenizer;
  EXPECT_THAT(error_of(write("exp/bad-root.yaml", std::string(kBase) + "paths: {root: .., base: x}\n")),
              HasSubstr("paths.base: unknown key"));
}

// A repeated key would silently lose one of its blocks (yaml-cpp reads the first).
TEST_F(TrainConfigTest, DuplicateKeysAreErrorsNamingBothLines) {
  const auto top = write("dup.yaml", std::string(kBase) + "train:\n  seed: 4\n");
  const auto msg = error_of(top);
  EXPECT_THAT(msg, HasSubstr(top + ":12:1: train: duplicate key (first at " + top + ":7:1)"));
  const auto nested = write("dup2.yaml", std::string(kBase).replace(std::string(kBase).find("  seed: 3"), 9,
                                                                    "  seed: 3\n  seed: 5"));
  EXPECT_THAT(error_of(nested), HasSubstr("train.seed: duplicate key"));
}

// Values given with --set are blamed on the override, not on line 1 of the file.
TEST_F(TrainConfigTest, OverrideErrorsNameTheOverride) {
  const auto path = write("ok.yaml", kBase);
  const auto msg = error_of(path, {"train.max_steps=lots"});
  EXPECT_THAT(msg, HasSubstr("--set: train.max_steps: expected an integer, got \"lots\""));
  EXPECT_THAT(msg, ::testing::Not(HasSubstr(":1:1")));
  EXPECT_THAT(error_of(path, {"schedule.name=sometimes"}), HasSubstr("--set: schedule.name"));
}

TEST_F(TrainConfigTest, NumbersOutsideTheirRangeAreErrors) {
  const auto path = write("ok.yaml", kBase);
  EXPECT_THAT(error_of(path, {"train.max_steps=-5"}), HasSubstr("train.max_steps: must be >= 0"));
  EXPECT_THAT(error_of(path, {"train.threads=100000"}), HasSubstr("train.threads: must be in [0, 1024]"));
  EXPECT_THAT(error_of(path, {"lora.alpha=-16"}), HasSubstr("lora.alpha: must be positive"));
  EXPECT_THAT(error_of(path, {"eval.batch_size=0"}), HasSubstr("eval.batch_size: must be positive"));
  EXPECT_THAT(error_of(path, {"checkpoint.every_steps=-1"}), HasSubstr("checkpoint.every_steps: must be >= 0"));
  EXPECT_THAT(error_of(path, {"eval.split=\"\""}), HasSubstr("eval.split: must name a split"));
  EXPECT_THAT(error_of(path, {"train.bf16_lora=true"}), HasSubstr("train.bf16_lora: needs train.bf16: true"));
}

TEST_F(TrainConfigTest, ResolvedYamlReloadsToTheSameValues) {
  const auto a = load_train_config(write("ok.yaml", kBase),
                                   {"train.max_steps=7", "lora.target_modules=[q_proj, v_proj]",
                                    "optim.weight_decay=0.25", "train.bf16=true", "train.bf16_lora=true"});
  const auto yaml = to_yaml(a);
  const auto b = load_train_config(write("resolved.yaml", yaml));
  EXPECT_EQ(to_yaml(b), yaml);
  EXPECT_EQ(b.train.max_steps, 7);
  EXPECT_EQ(b.train.seed, 3u);
  EXPECT_EQ(b.lora.target_modules, (std::vector<std::string>{"q_proj", "v_proj"}));
  EXPECT_DOUBLE_EQ(b.optim.weight_decay, 0.25);
  EXPECT_DOUBLE_EQ(b.optim.lr, 1e-3);
  EXPECT_TRUE(b.train.bf16);
  EXPECT_TRUE(b.train.bf16_lora);
  EXPECT_EQ(b.lora.target_regex, a.lora.target_regex);
  EXPECT_DOUBLE_EQ(b.optim.eps, a.optim.eps);
}

TEST_F(TrainConfigTest, YamlSyntaxErrorNamesFileAndLine) {
  // Line 5 has a second ':' in a plain scalar mapping value.
  std::string text = kBase;
  text.replace(text.find("  projector_lr: 1.0e-3"), 22, "  projector_lr: a: b");
  const auto path = write("syntax.yaml", text);
  EXPECT_THAT(error_of(path), HasSubstr(path + ":5:"));
  EXPECT_THAT(error_of(dir + "/missing.yaml"), HasSubstr(dir + "/missing.yaml: cannot open"));
}

TEST_F(TrainConfigTest, MotifTrainExitsTwoOnConfigError) {
  std::string text = kBase;
  text.replace(text.find("max_steps"), 9, "max_stepz");
  const auto path = write("bad.yaml", text);
  std::string log;
  EXPECT_EQ(test::run_command(fmt::format("{} train --config {} --out {}/run", test::motif_binary(), path, dir),
                              &log),
            2)
      << log;
  EXPECT_THAT(log, HasSubstr("train.max_stepz"));
  EXPECT_THAT(log, HasSubstr(path + ":9:3"));
  // --set errors too.
  EXPECT_EQ(test::run_command(fmt::format("{} train --config {} --set optim.lr=fast --out {}/run2",
                                          test::motif_binary(), write("ok.yaml", kBase), dir),
                              &log),
            2)
      << log;
  EXPECT_THAT(log, HasSubstr("optim.lr: expected a number"));
  // Thread counts and image sizes have upper bounds, checked before anything is allocated.
  EXPECT_EQ(test::run_command(fmt::format("{} --threads 100000 train --config {} --out {}/run3", test::motif_binary(),
                                          write("ok.yaml", kBase), dir),
                              &log),
            2)
      << log;
  EXPECT_THAT(log, HasSubstr("--threads"));
  EXPECT_EQ(test::run_command(fmt::format("{} preprocess --image {}/x.png --size 60000 --out {}/x.safetensors",
                                          test::motif_binary(), dir, dir),
                              &log),
            2)
      << log;
  EXPECT_THAT(log, HasSubstr("--size"));
}

}  // namespace
}  // namespace motif::train
