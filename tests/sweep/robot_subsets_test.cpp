// Robot subsets of the co-training sweep: nested (20 ⊂ 50 ⊂ 100), deterministic, independent of N,
// not the manifest order, and the val/test demos untouched in every cell.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>
#include <vector>

#include "common/error.h"
#include "sweep/robot_subsets.h"

namespace motif::sweep {
namespace {
using ::testing::HasSubstr;

data::Demo demo(const std::string& id, const std::string& agent, const std::string& split) {
  data::Demo d;
  d.id = id;
  d.agent = agent;
  d.split = split;
  d.category = "shake";
  d.motion = "move " + id;
  return d;
}

// 30 human + 120 robot training demos, 10 val and 10 test demos of each agent, interleaved.
std::vector<data::Demo> demos() {
  std::vector<data::Demo> out;
  for (int i = 0; i < 120; ++i) {
    if (i < 30) out.push_back(demo("human-" + std::to_string(i), "human", "train"));
    out.push_back(demo("robot-" + std::to_string(i), "robot", "train"));
    if (i < 10) {
      out.push_back(demo("human-val-" + std::to_string(i), "human", "val"));
      out.push_back(demo("robot-test-" + std::to_string(i), "robot", "test"));
      out.push_back(demo("robot-val-" + std::to_string(i), "robot", "val"));
      out.push_back(demo("human-test-" + std::to_string(i), "human", "test"));
    }
  }
  return out;
}

std::set<std::string> robot_train_ids(const std::vector<data::Demo>& ds) {
  std::set<std::string> out;
  for (const auto& d : ds) {
    if (d.agent == "robot" && d.split == "train") out.insert(d.id);
  }
  return out;
}

std::vector<std::string> ids_of_split(const std::vector<data::Demo>& ds, const std::string& split) {
  std::vector<std::string> out;
  for (const auto& d : ds) {
    if (d.split == split) out.push_back(d.id);
  }
  return out;
}

TEST(RobotSubsets, NestedDeterministicAndEvalSplitsUntouched) {
  const auto all = demos();
  std::vector<std::set<std::string>> subsets;
  for (const int n : {20, 50, 100}) {
    CellCounts counts;
    const auto cell = select_cell_demos(all, {false, n}, "train", 0, &counts);
    EXPECT_EQ(counts.robot_train, n);
    EXPECT_EQ(counts.human_train, 0);
    EXPECT_EQ(counts.other, 40);
    subsets.push_back(robot_train_ids(cell));
    EXPECT_EQ(subsets.back().size(), static_cast<size_t>(n));
    // Same call, same subset; with human demos added, the same robot subset.
    EXPECT_EQ(robot_train_ids(select_cell_demos(all, {false, n}, "train", 0)), subsets.back());
    const auto with_human = select_cell_demos(all, {true, n}, "train", 0, &counts);
    EXPECT_EQ(counts.human_train, 30);
    EXPECT_EQ(robot_train_ids(with_human), subsets.back());
    // Val and test: every demo, in manifest order, in every cell.
    EXPECT_EQ(ids_of_split(cell, "val"), ids_of_split(all, "val"));
    EXPECT_EQ(ids_of_split(cell, "test"), ids_of_split(all, "test"));
    EXPECT_EQ(ids_of_split(with_human, "test"), ids_of_split(all, "test"));
  }
  EXPECT_TRUE(std::includes(subsets[1].begin(), subsets[1].end(), subsets[0].begin(), subsets[0].end()));
  EXPECT_TRUE(std::includes(subsets[2].begin(), subsets[2].end(), subsets[1].begin(), subsets[1].end()));

  // A seeded hash order, not the first N of the manifest.
  std::set<std::string> first20;
  for (int i = 0; i < 20; ++i) first20.insert("robot-" + std::to_string(i));
  EXPECT_NE(subsets[0], first20);
  // Another subset seed picks another subset; the order does not depend on the input order.
  EXPECT_NE(robot_train_ids(select_cell_demos(all, {false, 20}, "train", 7)), subsets[0]);
  auto reversed = all;
  std::reverse(reversed.begin(), reversed.end());
  EXPECT_EQ(robot_train_ids(select_cell_demos(reversed, {false, 20}, "train", 0)), subsets[0]);
}

TEST(RobotSubsets, HumanOnlyAndAll) {
  const auto all = demos();
  CellCounts counts;
  const auto human_only = select_cell_demos(all, {true, 0}, "train", 0, &counts);
  EXPECT_EQ(counts.human_train, 30);
  EXPECT_EQ(counts.robot_train, 0);
  EXPECT_TRUE(robot_train_ids(human_only).empty());
  const auto everything = select_cell_demos(all, {true, std::nullopt}, "train", 0, &counts);
  EXPECT_EQ(everything.size(), all.size());
  EXPECT_EQ(counts.robot_train, 120);
}

TEST(RobotSubsets, TooManyRobotDemosIsAnError) {
  try {
    select_cell_demos(demos(), {false, 121}, "train", 0);
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("121"));
    EXPECT_THAT(e.what(), HasSubstr("only 120"));
  }
}

}  // namespace
}  // namespace motif::sweep
