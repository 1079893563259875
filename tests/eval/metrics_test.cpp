// Tests eval/metrics.cpp against confusion tables and curves computed by hand.
#include "eval/metrics.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "tests/eval/metrics_fixture.h"

namespace motif::eval {
namespace {

using ::testing::HasSubstr;

const CategoryMetrics& find(const MetricsTable& t, const std::string& name) {
  for (const auto& c : t.per_task) {
    if (c.category == name) return c;
  }
  throw std::runtime_error("no category " + name);
}

void expect_counts(const Confusion& c, int64_t tp, int64_t fp, int64_t tn, int64_t fn) {
  EXPECT_EQ(c.tp, tp);
  EXPECT_EQ(c.fp, fp);
  EXPECT_EQ(c.tn, tn);
  EXPECT_EQ(c.fn, fn);
  EXPECT_EQ(c.n(), tp + fp + tn + fn);
}

void expect_value(const std::optional<double>& actual, double expected, const char* what) {
  ASSERT_TRUE(actual.has_value()) << what << " should be defined";
  EXPECT_NEAR(*actual, expected, 1e-12) << what;
}

TEST(P1FromLogits, MatchesSoftmaxForModerateLogits) {
  const double l0 = 2.0;
  const double l1 = -1.0;
  const double naive = std::exp(l1) / (std::exp(l0) + std::exp(l1));
  EXPECT_NEAR(p1_from_logits(l0, l1), naive, 1e-15);
  EXPECT_DOUBLE_EQ(p1_from_logits(0.0, 0.0), 0.5);
}

TEST(P1FromLogits, StableForLargeLogits) {
  const double sigmoid_1 = 1.0 / (1.0 + std::exp(-1.0));  // softmax([1000, 1001])[1]
  EXPECT_NEAR(p1_from_logits(1000.0, 1001.0), sigmoid_1, 1e-15);
  EXPECT_NEAR(p1_from_logits(1001.0, 1000.0), 1.0 - sigmoid_1, 1e-15);
  EXPECT_NEAR(p1_from_logits(-1000.0, -999.0), sigmoid_1, 1e-15);
  EXPECT_DOUBLE_EQ(p1_from_logits(-1000.0, 1000.0), 1.0);
  EXPECT_DOUBLE_EQ(p1_from_logits(1000.0, -1000.0), 0.0);
  const double extreme = p1_from_logits(1e308, -1e308);  // l1 - l0 overflows to -inf
  EXPECT_FALSE(std::isnan(extreme));
  EXPECT_DOUBLE_EQ(extreme, 0.0);
}

TEST(P1FromLogits, RejectsNonFiniteLogits) {
  EXPECT_THROW(p1_from_logits(std::nan(""), 0.0), Error);
  EXPECT_THROW(p1_from_logits(0.0, INFINITY), Error);
}

TEST(DecisionRule, ArgmaxTieIsZeroThresholdIsInclusive) {
  const DecisionRule am = DecisionRule::argmax();
  EXPECT_EQ(am.decide(0.5), 0);
  EXPECT_EQ(am.decide(0.5000001), 1);
  EXPECT_EQ(am.decide(0.4999999), 0);
  EXPECT_EQ(am.decide(p1_from_logits(3.0, 3.0)), 0);  // equal logits
  const DecisionRule t = DecisionRule::threshold(0.5);
  EXPECT_EQ(t.decide(0.5), 1);
  EXPECT_EQ(t.decide(0.49), 0);
  EXPECT_EQ(DecisionRule::threshold(0.3).decide(0.35), 1);
  EXPECT_EQ(DecisionRule::threshold(0.0).decide(0.0), 1);
  EXPECT_THROW(DecisionRule::threshold(1.5), Error);
  EXPECT_THROW(DecisionRule::threshold(std::nan("")), Error);
}

TEST(ComputeMetrics, PerCategoryConfusionByHand) {
  const MetricsTable t =
      compute_metrics(test::hand_records(), DecisionRule::argmax(), test::hand_categories());
  ASSERT_EQ(t.per_task.size(), 5u);

  const auto& pick = find(t, "pick");
  expect_counts(pick.counts, 2, 1, 2, 1);
  expect_value(pick.scores.precision, 2.0 / 3.0, "pick precision");
  expect_value(pick.scores.recall, 2.0 / 3.0, "pick recall");
  expect_value(pick.scores.f1, 2.0 / 3.0, "pick f1");
  expect_value(pick.scores.accuracy, 4.0 / 6.0, "pick accuracy");

  const auto& shake = find(t, "shake");  // all negative, nothing predicted positive
  expect_counts(shake.counts, 0, 0, 2, 0);
  EXPECT_FALSE(shake.scores.precision.has_value());
  EXPECT_FALSE(shake.scores.recall.has_value());
  EXPECT_FALSE(shake.scores.f1.has_value());
  expect_value(shake.scores.accuracy, 1.0, "shake accuracy");

  const auto& wave = find(t, "wave");  // all negative, one false positive
  expect_counts(wave.counts, 0, 1, 1, 0);
  expect_value(wave.scores.precision, 0.0, "wave precision");
  EXPECT_FALSE(wave.scores.recall.has_value());
  EXPECT_FALSE(wave.scores.f1.has_value());
  expect_value(wave.scores.accuracy, 0.5, "wave accuracy");

  const auto& stir = find(t, "stir");
  expect_counts(stir.counts, 3, 0, 0, 1);
  expect_value(stir.scores.precision, 1.0, "stir precision");
  expect_value(stir.scores.recall, 0.75, "stir recall");
  expect_value(stir.scores.f1, 6.0 / 7.0, "stir f1");  // 2*3 / (2*3 + 0 + 1)
  expect_value(stir.scores.accuracy, 0.75, "stir accuracy");

  const auto& empty = find(t, "empty");
  expect_counts(empty.counts, 0, 0, 0, 0);
  EXPECT_FALSE(empty.scores.precision || empty.scores.recall || empty.scores.f1 ||
               empty.scores.accuracy);
}

TEST(ComputeMetrics, MicroPoolsCountsMacroAveragesDefinedValues) {
  const MetricsTable t =
      compute_metrics(test::hand_records(), DecisionRule::argmax(), test::hand_categories());
  EXPECT_EQ(t.overall.category, "overall");
  expect_counts(t.overall.counts, 5, 2, 5, 2);
  expect_value(t.overall.scores.precision, 5.0 / 7.0, "micro precision");
  expect_value(t.overall.scores.recall, 5.0 / 7.0, "micro recall");
  expect_value(t.overall.scores.f1, 10.0 / 14.0, "micro f1");
  expect_value(t.overall.scores.accuracy, 10.0 / 14.0, "micro accuracy");

  // precision: pick 2/3, wave 0, stir 1; recall: pick 2/3, stir 3/4; f1: pick 2/3, stir 6/7;
  // accuracy: pick 2/3, shake 1, wave 1/2, stir 3/4. "empty" enters nothing.
  expect_value(t.macro.mean.precision, (2.0 / 3.0 + 0.0 + 1.0) / 3.0, "macro precision");
  expect_value(t.macro.mean.recall, (2.0 / 3.0 + 0.75) / 2.0, "macro recall");
  expect_value(t.macro.mean.f1, (2.0 / 3.0 + 6.0 / 7.0) / 2.0, "macro f1");
  expect_value(t.macro.mean.accuracy, (2.0 / 3.0 + 1.0 + 0.5 + 0.75) / 4.0, "macro accuracy");
  EXPECT_EQ(t.macro.precision_categories, 3);
  EXPECT_EQ(t.macro.recall_categories, 2);
  EXPECT_EQ(t.macro.f1_categories, 2);
  EXPECT_EQ(t.macro.accuracy_categories, 4);
  EXPECT_EQ(t.macro.total_categories, 5);
}

TEST(ComputeMetrics, ThresholdRuleChangesDecisions) {
  const auto pick = filter_records(test::hand_records(), "", "");
  // Threshold 0.5 is inclusive: pick's p1 = 0.5 negative becomes a false positive.
  const MetricsTable half = compute_metrics(pick, DecisionRule::threshold(0.5));
  expect_counts(find(half, "pick").counts, 2, 2, 1, 1);
  // Threshold 0.8: only pick's 0.9 is positive.
  const MetricsTable high = compute_metrics(pick, DecisionRule::threshold(0.8));
  expect_counts(find(high, "pick").counts, 1, 0, 3, 2);
  expect_counts(find(high, "stir").counts, 1, 0, 0, 3);
  EXPECT_EQ(high.rule, "p1 >= 0.8");
}

TEST(ComputeMetrics, OrderListedFirstThenOthersSorted) {
  const std::vector<EvalRecord> records{
      {"zeta", 1, 0.9, "robot", "val"}, {"alpha", 0, 0.1, "robot", "val"},
      {"mid", 1, 0.9, "robot", "val"}};
  const MetricsTable t = compute_metrics(records, DecisionRule::argmax(), {"mid", "none"});
  ASSERT_EQ(t.per_task.size(), 4u);
  EXPECT_EQ(t.per_task[0].category, "mid");
  EXPECT_EQ(t.per_task[1].category, "none");
  EXPECT_EQ(t.per_task[2].category, "alpha");
  EXPECT_EQ(t.per_task[3].category, "zeta");
  EXPECT_THROW(compute_metrics(records, DecisionRule::argmax(), {"mid", "mid"}), Error);
}

TEST(ComputeMetrics, NoRecordsGivesUndefinedEverything) {
  const MetricsTable t = compute_metrics({}, DecisionRule::argmax(), {"a"});
  EXPECT_EQ(t.overall.counts.n(), 0);
  EXPECT_FALSE(t.overall.scores.accuracy.has_value());
  EXPECT_FALSE(t.macro.mean.precision.has_value());
  EXPECT_EQ(t.macro.accuracy_categories, 0);
}

TEST(ComputeMetrics, InvalidRecordErrorNamesTheRecord) {
  std::vector<EvalRecord> records = test::hand_records();
  records[3].label = 2;
  try {
    compute_metrics(records, DecisionRule::argmax());
    FAIL() << "expected motif::Error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("eval record 3"));
    EXPECT_THAT(e.what(), HasSubstr("'pick'"));
    EXPECT_THAT(e.what(), HasSubstr("label must be 0 or 1, got 2"));
  }
  records = test::hand_records();
  records[0].p1 = 1.5;
  EXPECT_THROW(compute_metrics(records, DecisionRule::argmax()), Error);
  records[0].p1 = std::nan("");
  EXPECT_THROW(precision_recall_curve(records), Error);
}

TEST(FilterRecords, BySplitAndAgent) {
  const auto records = test::hand_records();
  EXPECT_EQ(filter_records(records, "test").size(), 3u);
  EXPECT_EQ(filter_records(records, "val", "human").size(), 4u);
  EXPECT_EQ(filter_records(records, "", "human").size(), 4u);
  EXPECT_EQ(filter_records(records, "").size(), records.size());
}

TEST(PrecisionRecallCurve, HandExampleAndAveragePrecision) {
  // labels 0 0 1 1, scores 0.1 0.4 0.35 0.8. From the top:
  //   t=0.8:  TP 1 FP 0 -> P 1,   R 0.5
  //   t=0.4:  TP 1 FP 1 -> P 0.5, R 0.5
  //   t=0.35: TP 2 FP 1 -> P 2/3, R 1
  //   t=0.1:  TP 2 FP 2 -> P 0.5, R 1
  // AP = 0.5 * 1 + 0 * 0.5 + 0.5 * 2/3 + 0 * 0.5 = 5/6.
  const std::vector<EvalRecord> records{{"c", 0, 0.1, "", ""},
                                        {"c", 0, 0.4, "", ""},
                                        {"c", 1, 0.35, "", ""},
                                        {"c", 1, 0.8, "", ""}};
  const auto curve = precision_recall_curve(records);
  ASSERT_EQ(curve.size(), 4u);
  const double thresholds[] = {0.1, 0.35, 0.4, 0.8};
  const double precision[] = {0.5, 2.0 / 3.0, 0.5, 1.0};
  const double recall[] = {1.0, 1.0, 0.5, 0.5};
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(curve[i].threshold, thresholds[i]) << i;
    EXPECT_NEAR(curve[i].precision, precision[i], 1e-12) << i;
    EXPECT_NEAR(curve[i].recall, recall[i], 1e-12) << i;
  }
  EXPECT_EQ(curve[1].tp, 2);
  EXPECT_EQ(curve[1].fp, 1);
  EXPECT_EQ(curve[3].fn, 1);
  expect_value(average_precision(curve), 5.0 / 6.0, "AP");

  // The curve agrees with compute_metrics at each threshold.
  for (const auto& p : curve) {
    const auto t = compute_metrics(records, DecisionRule::threshold(p.threshold));
    EXPECT_EQ(t.overall.counts.tp, p.tp);
    EXPECT_EQ(t.overall.counts.fp, p.fp);
    expect_value(t.overall.scores.precision, p.precision, "precision at threshold");
  }
}

TEST(PrecisionRecallCurve, TiedScoresShareOnePoint) {
  // p1 0.5 (label 1), 0.5 (label 0), 0.2 (label 1):
  //   t=0.5: TP 1 FP 1 -> P 0.5, R 0.5;  t=0.2: TP 2 FP 1 -> P 2/3, R 1.
  // AP = 0.5 * 0.5 + 0.5 * 2/3 = 7/12.
  const std::vector<EvalRecord> records{
      {"c", 1, 0.5, "", ""}, {"c", 0, 0.5, "", ""}, {"c", 1, 0.2, "", ""}};
  const auto curve = precision_recall_curve(records);
  ASSERT_EQ(curve.size(), 2u);
  EXPECT_NEAR(curve[1].precision, 0.5, 1e-12);
  EXPECT_NEAR(curve[0].precision, 2.0 / 3.0, 1e-12);
  expect_value(average_precision(curve), 7.0 / 12.0, "AP");
}

TEST(PrecisionRecallCurve, NoPositivesIsEmpty) {
  const std::vector<EvalRecord> records{{"c", 0, 0.5, "", ""}, {"c", 0, 0.7, "", ""}};
  EXPECT_TRUE(precision_recall_curve(records).empty());
  EXPECT_TRUE(precision_recall_curve({}).empty());
  EXPECT_FALSE(average_precision({}).has_value());
}

TEST(AveragePrecision, RejectsUnsortedCurve) {
  std::vector<PrPoint> curve(2);
  curve[0].threshold = 0.8;
  curve[1].threshold = 0.2;
  EXPECT_THROW(average_precision(curve), Error);
}

}  // namespace
}  // namespace motif::eval
