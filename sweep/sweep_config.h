// What `motif sweep` runs, read strictly from YAML (configs/ablations/*.yaml) with `--set key=value`
// overrides applied first. Unknown keys and wrong types are ConfigErrors with file:line:col and
// the dotted key, like the training config.
//
// Schema (paths are relative to the working directory, like every motif config):
//   kind: cotrain | representations         # default cotrain
//   out: out/sweeps/cotrain                  # SWEEP folder (motif sweep --out overrides)
//   data:                                    # exactly one of manifests / synth
//     manifests: [FILE, {path: FILE, split: val, agent: robot, category: shake}, ...]
//     root: DIR                              # what the manifest paths are relative to
//     synth: {human: 140, robot: 140, seed: 1, frame_size: 128, frames: 24}   # -> SWEEP/data
//   shards: {representation: traj, negatives: 10, image_size: 336, negative_pool: split,
//            demos_per_shard: 256, max_video_frames: 64}
//   representations: [raw, storyboard-2, storyboard-4, storyboard-9, flow, traj]   # kind representations
//   run:
//     config: configs/demo.yaml              # base training config
//     overrides: {train: {max_steps: 300}}   # merged into it (a YAML tree)
//   cells: [{human: true, robot: 0}, {human: false, robot: 20}, ...]   # kind cotrain; robot: N | all
//   seeds: [0]                               # training seeds (train.seed)
//   subset_seed: 0                           # order of the robot training demos (one fixed subset)
//   eval: {val_split: val, test_split: test, adapter: final|best, batch_size: 32, max_items: 0}
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/enum_names.h"
#include "data/build_shards.h"

namespace YAML {
class Node;
}

namespace motif::sweep {

// cotrain: the paper's human/robot co-training cells; representations: one cell per motion
// representation.
enum class SweepKind { kCotrain, kRepresentations };
inline constexpr EnumName<SweepKind> kSweepKinds[] = {{"cotrain", SweepKind::kCotrain},
                                                      {"representations", SweepKind::kRepresentations}};

// Which adapter of a finished run is evaluated: RUN/adapter (the last step's) or RUN/best.
enum class AdapterChoice { kFinal, kBest };
inline constexpr EnumName<AdapterChoice> kAdapterChoices[] = {{"final", AdapterChoice::kFinal},
                                                              {"best", AdapterChoice::kBest}};

struct SweepManifest {
  std::string path;
  std::optional<std::string> split;     // for MotIF-1K entries without one (default train)
  std::optional<std::string> agent;
  std::optional<std::string> category;
};

struct SweepSynth {
  int human = 140;
  int robot = 140;
  uint64_t seed = 1;
  int frame_size = 128;
  int frames = 24;
};

struct SweepData {
  std::vector<SweepManifest> manifests;
  std::string root;
  std::optional<SweepSynth> synth;
};

struct SweepShards {
  std::string representation = "traj";  // kind cotrain only
  int negatives = 10;
  int image_size = 336;
  data::NegativePoolScope negative_pool = data::NegativePoolScope::kSplit;
  int demos_per_shard = 256;
  int max_video_frames = 64;
};

struct SweepRun {
  std::string config;       // base TrainConfig YAML
  std::string overrides;    // YAML mapping merged into it (kept as text; empty: none)
};

struct SweepCellSpec {
  bool human = true;
  std::optional<int> robot;  // empty: all robot training demos
};

struct SweepEval {
  std::string val_split = "val";
  std::string test_split = "test";
  AdapterChoice adapter = AdapterChoice::kFinal;
  int64_t batch_size = 32;
  int64_t max_items = 0;          // 0: every pair of the split
};

struct SweepConfig {
  std::string source_file;
  SweepKind kind = SweepKind::kCotrain;
  std::string out;
  SweepData data;
  SweepShards shards;
  std::vector<std::string> representations;  // kind representations
  SweepRun run;
  std::vector<SweepCellSpec> cells;           // kind cotrain
  std::vector<uint64_t> seeds{0};
  uint64_t subset_seed = 0;
  SweepEval eval;
};

// Reads `path`, applies overrides ("seeds=[0,1,2]", "run.overrides.train.max_steps=20"), validates.
SweepConfig load_sweep_config(const std::string& path, const std::vector<std::string>& overrides = {});
SweepConfig sweep_config_from_yaml(const YAML::Node& root, const std::string& file);

// The paper's cell order: human only, robot only ascending, human + robot ascending ("all" last).
void sort_cells_paper_order(std::vector<SweepCellSpec>& cells);

// "human only", "robot only 20", "human + robot 50", "human + robot all".
std::string cell_display_name(const SweepCellSpec& cell);
// Folder name: "human-only", "robot-only-20", "human-robot-50", "human-robot-all".
std::string cell_folder_name(const SweepCellSpec& cell);

}  // namespace motif::sweep
