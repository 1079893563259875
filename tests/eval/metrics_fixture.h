// A hand-made evaluation shared by the metrics and report tests. Expected values are derived by
// hand in the comments (argmax rule: predict 1 iff p1 > 0.5).
#pragma once

#include <string>
#include <vector>

#include "eval/metrics.h"

namespace motif::eval::test {

// pick:  labels 1 1 1 0 0 0, p1 .9 .7 .3 .6 .2 .5   -> TP 2, FN 1, FP 1, TN 2 (0.5 is a tie -> 0)
// shake: all negative, no positive prediction        -> TN 2; precision, recall, F1 undefined
// wave:  all negative, one false positive            -> FP 1, TN 1; precision 0, recall undefined
// stir:  all positive, p1 .95 .55 .45 .51            -> TP 3, FN 1
// empty: listed category, no records                 -> all zero, every score undefined
inline std::vector<EvalRecord> hand_records() {
  return {
      {"pick", 1, 0.9, "robot", "val"},   {"pick", 1, 0.7, "human", "val"},
      {"pick", 1, 0.3, "robot", "val"},   {"pick", 0, 0.6, "robot", "test"},
      {"pick", 0, 0.2, "human", "val"},   {"pick", 0, 0.5, "robot", "val"},
      {"shake", 0, 0.1, "robot", "val"},  {"shake", 0, 0.4, "robot", "test"},
      {"wave", 0, 0.8, "human", "val"},   {"wave", 0, 0.2, "robot", "val"},
      {"stir", 1, 0.95, "robot", "test"}, {"stir", 1, 0.55, "robot", "val"},
      {"stir", 1, 0.45, "human", "val"},  {"stir", 1, 0.51, "robot", "val"},
  };
}

inline std::vector<std::string> hand_categories() {
  return {"pick", "shake", "wave", "stir", "empty"};
}

}  // namespace motif::eval::test
