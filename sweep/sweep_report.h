// The outputs of `motif sweep` from the per-(cell, seed) results: the co-training table in the
// layout of the MotIF paper (SWEEP/cotrain.md, .json, cotrain_val.png, cotrain_test.png) and the
// motion-representation table (SWEEP/representations.md, .json). All files are written atomically.
#pragma once

#include <nlohmann/json_fwd.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "eval/metrics.h"
#include "eval/report.h"

namespace motif::sweep {

struct SweepSeedResult {
  uint64_t seed = 0;
  eval::SeedResult result;
  int64_t val_n = 0;   // pairs evaluated
  int64_t test_n = 0;
};

// One row of a sweep table with everything needed to place and describe it.
struct SweepCellResult {
  std::string name;            // row label: "human only", "robot only 20", ..., or a representation
  std::string folder;          // SWEEP/cells/<folder>/
  bool human = true;
  int human_demos = 0;         // training demos actually used
  int robot_demos = 0;
  std::string representation;
  std::vector<SweepSeedResult> seeds;
};

// {"precision", "recall", "f1", "accuracy"}, null when undefined.
nlohmann::json scores_to_json(const eval::Scores& s);
eval::Scores scores_from_json(const nlohmann::json& j);

// What the report says about the setup (one line each under the table).
struct SweepDescription {
  std::string config_file;   // the sweep YAML
  std::string base_config;   // the training config the cells start from
  std::string data;          // "synth 140 human + 140 robot (seed 1)" or the manifests
  std::string shards;        // "traj, 10 negatives, 56 px"
  std::string eval;          // "final adapter, val split 'val', test split 'test'"
};

// SWEEP/cotrain.{md,json}, SWEEP/cotrain_val.png, SWEEP/cotrain_test.png; returns the paths.
std::vector<std::string> write_cotrain_report(const std::vector<SweepCellResult>& cells,
                                              const SweepDescription& description,
                                              const std::string& sweep_dir);

// The paths the report of a co-training (or representation) sweep is written to.
std::vector<std::string> report_paths(bool cotrain, const std::string& sweep_dir);

// SWEEP/representations.{md,json}; returns the paths.
std::vector<std::string> write_representation_report(const std::vector<SweepCellResult>& cells,
                                                     const SweepDescription& description,
                                                     const std::string& sweep_dir);

}  // namespace motif::sweep
