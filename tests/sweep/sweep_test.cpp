// `motif sweep` end to end on the tiny model (2 steps per run, 2 cells): dry run writes nothing,
// the sweep writes runs, markers and reports; a re-run skips both cells without touching them; an
// unfinished cell is resumed or redone; a finished cell with another configuration is refused.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "common/atomic_file.h"
#include "tests/support/test_support.h"

namespace motif::sweep {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

struct SweepTest : ::testing::Test {
  std::string dir = test::temp_dir("sweep");
  std::string sweep = dir + "/sweep";
  std::string config = dir + "/cotrain-tiny.yaml";

  void SetUp() override {
    write_text_atomically(
        config,
        fmt::format(R"(kind: cotrain
out: {out}
data:
  synth: {{human: 10, robot: 14, seed: 3, frame_size: 48, frames: 6}}
shards: {{representation: traj, negatives: 3, image_size: 28}}
run:
  config: {root}/configs/tiny.yaml
  overrides:
    tokenizer: {tok}
    train: {{max_steps: 2, batch_size: 4, threads: 1, log_every: 1}}
    eval: {{every_steps: 0, max_items: 8}}
    checkpoint: {{every_steps: 0, keep_last: 1}}
cells:
  - {{human: false, robot: 4}}
  - {{human: true, robot: 0}}
eval: {{max_items: 12, batch_size: 8}}
)",
                    fmt::arg("out", sweep), fmt::arg("root", test::repo_root()),
                    fmt::arg("tok", test::fixture("hf-tiny/tokenizer/tokenizer.model"))));
  }

  int sweep_command(const std::string& extra, std::string* log) const {
    return test::run_command(fmt::format("{} sweep --config {} {}", test::motif_binary(), config, extra), log);
  }

  static fs::file_time_type mtime(const std::string& path) { return fs::last_write_time(path); }
};

TEST_F(SweepTest, RunsThenSkipsFinishedCellsOnRerun) {
  std::string log;
  ASSERT_EQ(sweep_command("--dry-run", &log), 0) << log;
  EXPECT_THAT(log, HasSubstr("human only"));
  EXPECT_THAT(log, HasSubstr("robot only 4"));
  EXPECT_THAT(log, HasSubstr("seed-0: train"));
  EXPECT_FALSE(fs::exists(sweep)) << "a dry run must not write";

  ASSERT_EQ(sweep_command("", &log), 0) << log;
  EXPECT_THAT(log, HasSubstr("[1/2] human only seed 0: running"));
  EXPECT_THAT(log, HasSubstr("ETA"));
  const std::vector<std::string> runs{sweep + "/cells/human-only/seed-0", sweep + "/cells/robot-only-4/seed-0"};
  for (const auto& r : runs) {
    ASSERT_TRUE(fs::exists(r + "/done.json")) << r << "\n" << log;
    EXPECT_TRUE(fs::exists(r + "/adapter/adapter_model.safetensors"));
    EXPECT_TRUE(fs::exists(r + "/eval/val.md"));
    EXPECT_TRUE(fs::exists(r + "/eval/test.json"));
  }
  const auto done = nlohmann::json::parse(read_text_file(runs[1] + "/done.json"));
  EXPECT_EQ(done.at("robot_demos"), 4);
  EXPECT_EQ(done.at("human_demos"), 0);
  EXPECT_EQ(done.at("steps"), 2);
  // Both cells evaluate on the same full val/test pairs.
  const auto human = nlohmann::json::parse(read_text_file(runs[0] + "/done.json"));
  EXPECT_EQ(human.at("val_pairs"), done.at("val_pairs"));
  EXPECT_EQ(human.at("eval_shards"), done.at("eval_shards"));
  EXPECT_GT(done.at("val_pairs").get<int>(), 0);
  const std::string md = read_text_file(sweep + "/cotrain.md");
  const auto human_row = md.find("| human only |"), robot_row = md.find("| robot only 4 |");
  ASSERT_NE(human_row, std::string::npos) << md;
  ASSERT_NE(robot_row, std::string::npos) << md;
  EXPECT_LT(human_row, robot_row);  // paper order, whatever the YAML order
  EXPECT_TRUE(fs::exists(sweep + "/cotrain.json"));
  EXPECT_TRUE(fs::exists(sweep + "/cotrain_val.png"));
  EXPECT_TRUE(fs::exists(sweep + "/cotrain_test.png"));

  std::vector<std::string> before;
  std::vector<fs::file_time_type> times;
  for (const auto& r : runs) {
    before.push_back(read_text_file(r + "/done.json"));
    times.push_back(mtime(r + "/adapter/adapter_model.safetensors"));
    times.push_back(mtime(r + "/metrics.jsonl"));
  }
  ASSERT_EQ(sweep_command("", &log), 0) << log;
  EXPECT_THAT(log, HasSubstr("run: human only seed 0: skipped"));
  EXPECT_THAT(log, HasSubstr("run: robot only 4 seed 0: skipped"));
  EXPECT_THAT(log, Not(HasSubstr("step 1/2")));  // nothing trained
  for (size_t i = 0; i < runs.size(); ++i) {
    EXPECT_EQ(read_text_file(runs[i] + "/done.json"), before[i]);
    EXPECT_EQ(mtime(runs[i] + "/adapter/adapter_model.safetensors"), times[2 * i]);
    EXPECT_EQ(mtime(runs[i] + "/metrics.jsonl"), times[2 * i + 1]);
  }
  EXPECT_EQ(read_text_file(sweep + "/cotrain.md"), md);
}

TEST_F(SweepTest, UnfinishedCellIsRedoneAndChangedConfigRefused) {
  std::string log;
  ASSERT_EQ(sweep_command("", &log), 0) << log;
  const std::string a = sweep + "/cells/human-only/seed-0", b = sweep + "/cells/robot-only-4/seed-0";
  const auto b_done = read_text_file(b + "/done.json");

  // No marker, a checkpoint: resumed from it (nothing left to train), evaluated again.
  fs::remove(a + "/done.json");
  fs::remove(a + "/trained.json");
  ASSERT_EQ(sweep_command("", &log), 0) << log;
  EXPECT_THAT(log, HasSubstr("run: human only seed 0: resumed"));
  EXPECT_THAT(log, HasSubstr("run: robot only 4 seed 0: skipped"));
  EXPECT_TRUE(fs::exists(a + "/done.json"));
  EXPECT_EQ(read_text_file(b + "/done.json"), b_done);

  // No marker, no checkpoint: the run folder is cleared and the cell trained again.
  fs::remove(a + "/done.json");
  fs::remove(a + "/trained.json");
  fs::remove_all(a + "/checkpoints");
  const auto old_adapter = fs::last_write_time(a + "/adapter/adapter_model.safetensors");
  ASSERT_EQ(sweep_command("", &log), 0) << log;
  EXPECT_THAT(log, HasSubstr("run: human only seed 0: trained"));
  EXPECT_THAT(log, HasSubstr("step 2/2"));
  EXPECT_TRUE(fs::exists(a + "/done.json"));
  EXPECT_NE(fs::last_write_time(a + "/adapter/adapter_model.safetensors"), old_adapter);

  // A finished cell under another training configuration is refused, naming its marker.
  EXPECT_EQ(sweep_command("--set run.overrides.train.max_steps=3", &log), 2) << log;
  EXPECT_THAT(log, HasSubstr("done.json: this run was finished with another configuration"));
}

}  // namespace
}  // namespace motif::sweep
