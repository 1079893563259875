// The trainer's periodic evaluation on the run's own shards (train/trainer.h: InRunEvaluator):
// the detector's argmax decision over eval.split (eval.batch_size, eval.max_items,
// eval.shared_prefix), precision / recall / F1 / accuracy logged and recorded, eval.metric kept
// for choosing the best adapter.
#pragma once

#include "train/trainer.h"

namespace motif::eval {

train::InRunEvaluator shard_evaluator();

}  // namespace motif::eval
