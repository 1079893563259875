// `motif eval`: score a split of shards (or LLaVA model_vqa question files, eval/vqa_evaluation.h)
// with a trained detector, write the per-task tables (Markdown, CSV, JSON), per-agent tables,
// per-pair predictions, the precision-recall curve and model_vqa answers; return the overall scores.
#pragma once

#include <string>
#include <vector>

#include "distributed/process_group.h"
#include "eval/metrics.h"
#include "eval/vqa_answers.h"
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
  std::string model_id = "motif";   // model_vqa answers' "model_id"
  // Data-parallel (under motif launch): ranks score disjoint batches, every rank gets all the
  // scores, rank 0 alone writes the reports (byte-identical to one process's).
  distributed::ProcessGroup* group = nullptr;
};

MetricsTable run_evaluation(train::Session& session, const EvalRequest& request);

// What report_evaluation writes, for `name` (the split, or a question file's stem) under out_dir:
//   <name>.{md,csv,json}            per-task table over `categories` (plus any others found)
//   <name>_{human,robot}.*          the same per agent (zero counts, n/a where an agent has none)
//   predictions_<name>.csv          one row per pair
//   pr_<name>.json / .png           AP and the curve points / the plot
//   answers_<name>.jsonl            model_vqa answers (one per record, `answers` in record order)
//   gt_<name>.jsonl, questions_<name>.jsonl   with `write_questions` (shard evaluations: their
//                                   pairs numbered 0, 1, ... so parse_result can read them)
struct EvalOutputs {
  std::string out_dir, name, model_id = "motif";
  std::vector<std::string> categories;
  std::vector<VqaAnswer> answers;
  bool write_questions = false;
};
MetricsTable report_evaluation(const std::vector<EvalRecord>& records, const DecisionRule& rule,
                               const EvalOutputs& outputs);

}  // namespace motif::eval
