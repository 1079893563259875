// The main job's pipeline, small: `motif synth` (400 demos) -> build-shards (traj, 56 px) ->
// `motif train --config configs/demo.yaml` for 300 steps -> `motif eval` on val. A detector that
// guesses (P(1) independent of the pair) scores F1 ~0.15 here (1 positive per 11 pairs); the
// bound demands far more, so the model must have learned from the images and descriptions.
#include <fmt/format.h>
#include <gmock/gmock.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "tests/support/synth_shards.h"
#include "tests/support/test_support.h"

namespace motif::train {
namespace {

TEST(DemoPipeline, SmallRunLearnsFarAboveChance) {
  const auto dir = test::temp_dir("demo_pipeline");
  const auto motif = test::motif_binary();
  std::string log;
  ASSERT_EQ(test::run_command(fmt::format("{} synth --out {}/data --human 200 --robot 200 --seed 2", motif, dir), &log), 0)
      << log;
  ASSERT_EQ(test::run_command(fmt::format("{} build-shards --manifest {}/data/manifest.json --root {}/data --out "
                                          "{}/shards --representation traj --negatives 10 --image-size 56",
                                          motif, dir, dir, dir),
                              &log),
            0)
      << log;
  ASSERT_EQ(test::run_command(fmt::format("cd {} && {} train --config configs/demo.yaml --set data.shards={}/shards "
                                          "--set train.max_steps=300 --set eval.every_steps=0 "
                                          "--set checkpoint.every_steps=0 --out {}/run",
                                          test::repo_root(), motif, dir, dir),
                              &log),
            0)
      << log;
  ASSERT_EQ(test::run_command(fmt::format("cd {} && {} eval --run {}/run --shards {}/shards --split val --out {}/eval",
                                          test::repo_root(), motif, dir, dir, dir),
                              &log),
            0)
      << log;
  std::ifstream in(dir + "/eval/val.json");
  const auto report = nlohmann::json::parse(in);
  const auto& overall = report.at("overall");
  ASSERT_FALSE(overall.at("f1").is_null()) << report.dump(2);
  const double f1 = overall.at("f1").get<double>(), precision = overall.at("precision").get<double>();
  EXPECT_GE(overall.at("n").get<int>(), 400);
  EXPECT_GE(f1, 0.40) << "val F1 " << f1 << " (chance ~0.15)\n" << log;
  EXPECT_GE(precision, 0.27) << "val precision " << precision << " (chance 0.09)";

  // Beside the overall table: one per agent over the same categories, every pair's prediction,
  // and the PR curve's data.
  const auto n = overall.at("n").get<int64_t>();
  int64_t n_agents = 0;
  for (const char* agent : {"human", "robot"}) {
    std::ifstream agent_in(dir + "/eval/val_" + agent + ".json");
    ASSERT_TRUE(agent_in.good()) << agent;
    const auto a = nlohmann::json::parse(agent_in);
    EXPECT_EQ(a.at("per_task").size(), report.at("per_task").size()) << agent;
    n_agents += a.at("overall").at("n").get<int64_t>();
  }
  EXPECT_EQ(n_agents, n);
  std::ifstream predictions(dir + "/eval/predictions_val.csv");
  int64_t rows = 0;
  for (std::string line; std::getline(predictions, line);) ++rows;
  EXPECT_EQ(rows, n + 1);
  std::ifstream pr(dir + "/eval/pr_val.json");
  const auto curve = nlohmann::json::parse(pr);
  EXPECT_FALSE(curve.at("average_precision").is_null());
  EXPECT_GT(curve.at("points").size(), 1u);
}

}  // namespace
}  // namespace motif::train
