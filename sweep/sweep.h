// `motif sweep`: the MotIF ablations — the co-training study (human only, robot only and
// human + robot with N robot demos) and the motion-representation study — as one resumable job.
//
// SWEEP folder:
//   data/synth/                      `motif synth` output (data.synth only; reused while its options match)
//   data/manifest.json               every demo, in our manifest schema
//   shards/<representation>/         the full shard build (every demo): every cell is evaluated on it;
//                                    cells that train on every demo also train on it
//   cells/<cell>/manifest.json       a cell's demos: its training subset + every val/test demo
//   cells/<cell>/shards/             the cell's shard build (cells with a training subset)
//   cells/<cell>/seed-<s>/           the training run (config.yaml, metrics.jsonl, checkpoints/,
//                                    adapter/, ...), trained.json, eval/{val,test}.{md,csv,json},
//                                    eval/pr_*.png, and done.json (written last, atomically)
//   cotrain.md / .json / cotrain_val.png / cotrain_test.png      (kind cotrain)
//   representations.md / .json                                    (kind representations)
//
// Re-running skips every (cell, seed) whose done.json matches the current configuration (it is
// logged as skipped and nothing in its folder changes); a finished run with another
// configuration is an error (delete the folder or use another --out). An unfinished run is resumed
// from its newest checkpoint when its config.yaml is the one the sweep would write, and started
// again otherwise; a trained but not evaluated run is only evaluated.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sweep/sweep_config.h"
#include "sweep/sweep_report.h"

namespace motif::sweep {

struct SweepOptions {
  bool dry_run = false;  // print the plan (cells, demo counts, folders, what is done), write nothing
};

enum class SweepRunStatus { kSkipped, kTrained, kResumed, kEvaluated, kPlanned };

struct SweepRunOutcome {
  std::string cell;       // display name
  uint64_t seed = 0;
  std::string dir;        // SWEEP/cells/<cell>/seed-<s>
  SweepRunStatus status = SweepRunStatus::kPlanned;
  double seconds = 0.0;
};

struct SweepOutcome {
  std::vector<SweepRunOutcome> runs;
  std::vector<SweepCellResult> cells;  // empty on a dry run
  std::vector<std::string> reports;    // files written
  std::string plan;                    // human-readable plan (what --dry-run prints)
};

SweepOutcome run_sweep(const SweepConfig& config, const SweepOptions& options = {});

const char* to_string(SweepRunStatus status);

}  // namespace motif::sweep
