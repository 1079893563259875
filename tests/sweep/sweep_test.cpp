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

// Two workers on one sweep folder (`motif launch --nproc-per-node 2 -- sweep`): each run is trained
// by exactly one of them, both finish, and the report is written once and is the one-worker
// sweep's, byte for byte.
TEST_F(SweepTest, TwoWorkersShareTheRunsAndWriteTheOneWorkerReport) {
  std::string log;
  ASSERT_EQ(sweep_command("", &log), 0) << log;
  const auto one_md = read_text_file(sweep + "/cotrain.md"), one_json = read_text_file(sweep + "/cotrain.json");
  fs::remove_all(sweep);
  ASSERT_EQ(test::run_command(fmt::format("{} launch --nproc-per-node 2 --all-ranks --master-port {} -- sweep --config {}",
                                          test::motif_binary(), test::free_port(), config),
                              &log),
            0)
      << log;
  const auto count = [&](const std::string& what) {
    size_t n = 0;
    for (size_t at = log.find(what); at != std::string::npos; at = log.find(what, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count("human only seed 0: running"), 1u) << log;
  EXPECT_EQ(count("robot only 4 seed 0: running"), 1u) << log;
  EXPECT_EQ(count("(motif launch): runs are shared through the sweep folder's locks"), 2u) << log;
  EXPECT_EQ(count("the report of these results is already written"), 1u) << "written by one worker only\n" << log;
  EXPECT_EQ(read_text_file(sweep + "/cotrain.md"), one_md);
  EXPECT_EQ(read_text_file(sweep + "/cotrain.json"), one_json);
}

// A worker killed in the middle of a run: the next worker resumes that run from its checkpoint and
// skips what was finished.
TEST_F(SweepTest, AKilledWorkersRunIsResumedByTheNext) {
  const std::string longer = "--set run.overrides.train.max_steps=60 --set run.overrides.checkpoint.every_steps=5";
  const auto cmd = fmt::format("{} sweep --config {} {}", test::motif_binary(), config, longer);
  // Kill the first worker once the first run has an intact checkpoint (a state.json is written last,
  // and keep-last-N prunes an old one only after a newer one is complete).
  const auto first = sweep + "/cells/human-only/seed-0";
  std::string log;
  test::run_command(fmt::format("bash -c '{} > {}/killed.log 2>&1 & pid=$!; "
                                "for i in $(seq 1 3000); do ls {}/checkpoints/step-*/state.json > /dev/null 2>&1 && break; "
                                "sleep 0.01; done; kill -9 $pid; wait $pid'",
                                cmd, dir, first),
                    &log);
  ASSERT_TRUE(fs::exists(first + "/checkpoints")) << read_text_file(dir + "/killed.log");
  ASSERT_FALSE(fs::exists(first + "/done.json")) << "the worker was killed before it finished the run";
  ASSERT_EQ(test::run_command(cmd, &log), 0) << log;
  EXPECT_THAT(log, HasSubstr("run: human only seed 0: resumed"));
  EXPECT_TRUE(fs::exists(first + "/done.json"));
  EXPECT_TRUE(fs::exists(sweep + "/cotrain.md"));
}

}  // namespace
}  // namespace motif::sweep
