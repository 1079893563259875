#include "sweep/robot_subsets.h"

#include <fmt/format.h>

#include <algorithm>
#include <set>

#include "common/error.h"
#include "common/hashing.h"

namespace motif::sweep {

std::vector<data::Demo> ordered_robot_training_demos(const std::vector<data::Demo>& demos,
                                                     const std::string& train_split,
                                                     uint64_t subset_seed) {
  struct Keyed {
    uint64_t key;
    const data::Demo* demo;
  };
  std::vector<Keyed> keyed;
  for (const auto& d : demos) {
    if (d.agent == "robot" && d.split == train_split) {
      keyed.push_back({splitmix64(subset_seed ^ fnv1a64(d.id)), &d});
    }
  }
  std::sort(keyed.begin(), keyed.end(), [](const Keyed& a, const Keyed& b) {
    return a.key != b.key ? a.key < b.key : a.demo->id < b.demo->id;
  });
  std::vector<data::Demo> out;
  out.reserve(keyed.size());
  for (const auto& k : keyed) out.push_back(*k.demo);
  return out;
}

std::vector<data::Demo> select_cell_demos(const std::vector<data::Demo>& demos,
                                          const CellSelection& selection,
                                          const std::string& train_split, uint64_t subset_seed,
                                          CellCounts* counts) {
  const auto robots = ordered_robot_training_demos(demos, train_split, subset_seed);
  const size_t take = selection.robot ? static_cast<size_t>(std::max(*selection.robot, 0)) : robots.size();
  if (take > robots.size()) {
    throw ConfigError(fmt::format("cell asks for {} robot training demos but the data has only {} (split '{}')",
                                  take, robots.size(), train_split));
  }
  std::set<std::string> chosen;
  for (size_t i = 0; i < take; ++i) chosen.insert(robots[i].id);
  CellCounts c;
  std::vector<data::Demo> out;
  for (const auto& d : demos) {
    if (d.split != train_split) {
      out.push_back(d);
      ++c.other;
    } else if (d.agent == "human" && selection.human) {
      out.push_back(d);
      ++c.human_train;
    } else if (d.agent == "robot" && chosen.count(d.id)) {
      out.push_back(d);
      ++c.robot_train;
    }
  }
  if (c.human_train + c.robot_train == 0) {
    throw ConfigError(fmt::format("cell ({}, {} robot demos) has no training demos in split '{}'",
                                  selection.human ? "with human" : "robot only", take, train_split));
  }
  if (counts) *counts = c;
  return out;
}

}  // namespace motif::sweep
