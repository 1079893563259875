// `motif eval`: score a split of shards with a trained detector, write the per-task table
// (Markdown, CSV, JSON) and the precision-recall curve, return the overall scores.
#pragma once

#include <string>

#include "eval/metrics.h"
#include "train/session.h"

namespace motif::eval {

struct EvalRequest {
  std::string shards;
  std::string split = "val";
  std::optional<double> threshold;  // none: argmax (P(1) > 0.5)
  std::string out_dir;              // <out>/<split>.{md,csv,json}, <out>/pr_<split>.png
  int64_t batch_size = 32;
  int64_t max_items = 0;
  bool shared_prefix = true;        // score each demo's pairs as one group (same scores, faster)
};

MetricsTable run_evaluation(train::Session& session, const EvalRequest& request);

}  // namespace motif::eval
