// The training demos of one co-training cell: all human training demos or none, plus the first N
// robot training demos in a fixed seeded order, plus every demo of the other splits unchanged.
//
// The robot order is a pure function of (subset_seed, demo id): demos are sorted by
// splitmix64(subset_seed ^ fnv1a64(id)) (ties by id), independently of N and of the training
// seed. Taking a prefix of that order makes the subsets nested — the 20 robot demos lie inside the
// 50, which lie inside the 100 — and the same in every call, for every training seed (one fixed
// subset per N, as in the MotIF paper). Demos of non-training splits (val, test, ...) are never
// subsetted, so every cell is evaluated on the same pairs.
//
// Usage:
//   CellSelection sel{/*human=*/true, /*robot=*/50};
//   auto demos = select_cell_demos(all_demos, sel, "train", /*subset_seed=*/0);  // manifest order
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "data/manifest.h"

namespace motif::sweep {

// FNV-1a 64-bit of a string: a stable hash for demo ids and fingerprints.

// The robot demos of `train_split`, in the seeded order described above.
std::vector<data::Demo> ordered_robot_training_demos(const std::vector<data::Demo>& demos,
                                                     const std::string& train_split,
                                                     uint64_t subset_seed);

struct CellSelection {
  bool human = true;
  std::optional<int> robot;  // first N robot training demos; empty: all of them
};

// Counts of what a selection took from the training split.
struct CellCounts {
  int human_train = 0;
  int robot_train = 0;
  int other = 0;  // demos of the other splits (kept unchanged)
};

// The demos of a cell, in the order of `demos`. Throws ConfigError when the selection asks for
// more robot training demos than there are (naming both counts), or would train on nothing.
std::vector<data::Demo> select_cell_demos(const std::vector<data::Demo>& demos,
                                          const CellSelection& selection,
                                          const std::string& train_split, uint64_t subset_seed,
                                          CellCounts* counts = nullptr);

}  // namespace motif::sweep
