// MotIF success-detection metrics: per-task confusion counts, precision / recall / F1 / accuracy,
// micro (pooled) and macro (mean over categories) averages, precision-recall curve and AP.
//
// Usage:
//   std::vector<EvalRecord> records = ...;  // one per evaluated clip, p1 = p1_from_logits(l0, l1)
//   MetricsTable val = compute_metrics(filter_records(records, "val"), DecisionRule::argmax(),
//                                      /*categories=*/task_names);
//   std::vector<PrPoint> curve = precision_recall_curve(filter_records(records, "val"));
//   std::optional<double> ap = average_precision(curve);
//
// Undefined values (a zero denominator) are empty std::optional ("n/a"), never 0.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace motif::eval {

// One evaluated sample (a clip plus the question "did the motion succeed?").
struct EvalRecord {
  std::string category;  // task category, e.g. "shake"
  int label = 0;         // ground truth: 1 = success, 0 = failure
  double p1 = 0.0;       // model's P("1"), in [0, 1]
  std::string agent;     // "human" / "robot"
  std::string split;     // "val" / "test"
  std::string demo_id;   // the pair's demo, task and motion description (for predictions files)
  std::string task;
  std::string motion;
  double logit_diff = 0.0;  // logit("1") - logit("0")
};

// P("1") as MotIF reads it from the next-token logits of "0" and "1":
// softmax([logit_0, logit_1])[1] = sigmoid(logit_1 - logit_0), evaluated without overflow
// (p1_from_logits(1000, 1001) = sigmoid(1)). Throws motif::Error on a non-finite logit.
double p1_from_logits(double logit_0, double logit_1);

// Turns p1 into a 0/1 prediction.
//   argmax():       1 iff p1 > 0.5, i.e. logit_1 > logit_0; a tie (p1 == 0.5) predicts 0.
//   threshold(t):   1 iff p1 >= t (the convention of the PR curve below), t in [0, 1].
class DecisionRule {
 public:
  static DecisionRule argmax();
  static DecisionRule threshold(double t);

  int decide(double p1) const;
  std::string describe() const;  // "argmax (p1 > 0.5, tie -> 0)" or "p1 >= 0.3"
  bool is_argmax() const { return argmax_; }
  double value() const { return value_; }  // 0.5 for argmax

 private:
  DecisionRule(bool is_argmax, double value) : argmax_(is_argmax), value_(value) {}
  bool argmax_;
  double value_;
};

struct Confusion {
  int64_t tp = 0;
  int64_t fp = 0;
  int64_t tn = 0;
  int64_t fn = 0;

  int64_t n() const { return tp + fp + tn + fn; }
  void add(int label, int predicted);
  Confusion& operator+=(const Confusion& other);
};

// Ratios of a confusion table; empty when the denominator is 0.
//   precision = TP / (TP + FP)      recall = TP / (TP + FN)
//   accuracy  = (TP + TN) / n
//   f1        = 2 TP / (2 TP + FP + FN), defined only when precision and recall both are
//               (so a category without positives never gets an F1; F1 = 0 when P = R = 0).
struct Scores {
  std::optional<double> precision;
  std::optional<double> recall;
  std::optional<double> f1;
  std::optional<double> accuracy;
};

Scores scores_of(const Confusion& counts);

struct CategoryMetrics {
  std::string category;
  Confusion counts;
  Scores scores;
};

// Macro average: each metric is the unweighted mean over the categories where that metric is
// defined (so precision and recall may average different categories); empty when none is.
// Macro F1 is the mean of per-category F1, not the F1 of macro precision and recall.
struct MacroScores {
  Scores mean;
  int precision_categories = 0;  // how many categories entered each mean
  int recall_categories = 0;
  int f1_categories = 0;
  int accuracy_categories = 0;
  int total_categories = 0;
};

struct MetricsTable {
  std::string rule;                       // DecisionRule::describe()
  std::vector<CategoryMetrics> per_task;  // see compute_metrics for the order
  CategoryMetrics overall;                // micro: scores of the pooled counts; category "overall"
  MacroScores macro;
};

// Validates every record (label 0/1, p1 finite in [0, 1], non-empty category; errors name the
// record index and category) and tallies them. `categories` lists the tasks expected in the
// table, in display order; a listed category without records appears with zero counts and all
// scores empty (it does not enter the macro means). Categories found only in the records follow,
// sorted by name.
MetricsTable compute_metrics(const std::vector<EvalRecord>& records,
                             const DecisionRule& rule,
                             const std::vector<std::string>& categories = {});

// Records whose split (and agent) match; an empty argument matches everything.
std::vector<EvalRecord> filter_records(const std::vector<EvalRecord>& records,
                                       const std::string& split,
                                       const std::string& agent = "");

// One operating point: predict 1 iff p1 >= threshold.
struct PrPoint {
  double threshold = 0.0;
  double precision = 0.0;  // always defined: at least the records at `threshold` are positive
  double recall = 0.0;
  int64_t tp = 0;
  int64_t fp = 0;
  int64_t fn = 0;
};

// One point per distinct p1 (sorted ascending, so recall is non-increasing along the vector).
// Empty when there are no records or no positive labels (recall undefined). Validates like
// compute_metrics.
std::vector<PrPoint> precision_recall_curve(const std::vector<EvalRecord>& records);

// Step-wise average precision (scikit-learn's definition, no interpolation):
// AP = sum_k (R_k - R_{k-1}) * P_k over thresholds in decreasing order, R_0 = 0.
// Empty for an empty curve; throws unless thresholds ascend (precision_recall_curve's order).
std::optional<double> average_precision(const std::vector<PrPoint>& curve);

}  // namespace motif::eval
