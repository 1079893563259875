// Tests eval/report.cpp: Markdown, CSV and JSON contents of the hand-made evaluation, and the
// seed-aggregated sweep / representation tables.
#include "eval/report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "tests/eval/metrics_fixture.h"
#include "tests/support/test_support.h"

namespace motif::eval {
namespace {

using ::testing::HasSubstr;

MetricsTable hand_table() {
  return compute_metrics(test::hand_records(), DecisionRule::argmax(), test::hand_categories());
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<std::string> split_csv_simple(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.push_back(field);
  if (!line.empty() && line.back() == ',') fields.push_back("");
  return fields;
}

TEST(MetricsMarkdown, PaperLayoutWithDashForUndefined) {
  const std::string md = metrics_markdown(hand_table());
  const auto lines = lines_of(md);
  ASSERT_GE(lines.size(), 9u);
  EXPECT_EQ(lines[0], "| task | n | TP | FP | TN | FN | precision | recall | F1 | accuracy |");
  EXPECT_EQ(lines[2], "| pick | 6 | 2 | 1 | 2 | 1 | 0.667 | 0.667 | 0.667 | 0.667 |");
  EXPECT_EQ(lines[3], "| shake | 2 | 0 | 0 | 2 | 0 | — | — | — | 1.000 |");
  EXPECT_EQ(lines[4], "| wave | 2 | 0 | 1 | 1 | 0 | 0.000 | — | — | 0.500 |");
  EXPECT_EQ(lines[5], "| stir | 4 | 3 | 0 | 0 | 1 | 1.000 | 0.750 | 0.857 | 0.750 |");
  EXPECT_EQ(lines[6], "| empty | 0 | 0 | 0 | 0 | 0 | — | — | — | — |");
  // micro: 5/7 everywhere (accuracy 10/14); macro: 5/9, 17/24, 16/21, 35/48.
  EXPECT_EQ(lines[7], "| overall (micro) | 14 | 5 | 2 | 5 | 2 | 0.714 | 0.714 | 0.714 | 0.714 |");
  EXPECT_EQ(lines[8], "| macro | — | — | — | — | — | 0.556 | 0.708 | 0.762 | 0.729 |");
  EXPECT_THAT(md, HasSubstr("precision 3/5, recall 2/5, F1 2/5, accuracy 4/5"));
  EXPECT_THAT(md, HasSubstr("argmax"));
}

TEST(MetricsMarkdown, PercentStyleAndEscapedNames) {
  std::vector<EvalRecord> records{{"a|b", 1, 0.9, "", ""}, {"a|b", 0, 0.9, "", ""}};
  const std::string md = metrics_markdown(compute_metrics(records, DecisionRule::argmax()),
                                          TableStyle{3, /*percent=*/true});
  EXPECT_THAT(md, HasSubstr("| a\\|b | 2 | 1 | 1 | 0 | 0 | 50.0 | 100.0 | 66.7 | 50.0 |"));
}

TEST(MetricsCsv, RowsParseBackWithEmptyFieldsForUndefined) {
  const auto lines = lines_of(metrics_csv(hand_table()));
  ASSERT_EQ(lines.size(), 8u);  // header, 5 categories, overall, macro
  EXPECT_EQ(lines[0], "row,n,tp,fp,tn,fn,precision,recall,f1,accuracy");

  const auto pick = split_csv_simple(lines[1]);
  ASSERT_EQ(pick.size(), 10u);
  EXPECT_EQ(pick[0], "pick");
  EXPECT_EQ(pick[1], "6");
  EXPECT_NEAR(std::stod(pick[6]), 2.0 / 3.0, 1e-12);  // full precision in CSV

  const auto shake = split_csv_simple(lines[2]);
  ASSERT_EQ(shake.size(), 10u);
  EXPECT_EQ(shake[6], "");
  EXPECT_EQ(shake[7], "");
  EXPECT_EQ(shake[8], "");
  EXPECT_DOUBLE_EQ(std::stod(shake[9]), 1.0);

  const auto overall = split_csv_simple(lines[6]);
  EXPECT_EQ(overall[0], "overall");
  EXPECT_EQ(overall[2], "5");
  EXPECT_NEAR(std::stod(overall[9]), 10.0 / 14.0, 1e-12);

  const auto macro = split_csv_simple(lines[7]);
  ASSERT_EQ(macro.size(), 10u);
  EXPECT_EQ(macro[0], "macro");
  EXPECT_EQ(macro[1], "");
  EXPECT_NEAR(std::stod(macro[6]), 5.0 / 9.0, 1e-12);
}

TEST(MetricsCsv, QuotesAwkwardNames) {
  std::vector<EvalRecord> records{{"a,\"b\"", 1, 0.9, "", ""}};
  const auto lines = lines_of(metrics_csv(compute_metrics(records, DecisionRule::argmax())));
  EXPECT_EQ(lines[1].rfind("\"a,\"\"b\"\"\",1,1,0,0,0,", 0), 0u) << lines[1];
}

TEST(MetricsJson, NumbersAndNullsParseBack) {
  const nlohmann::json j = nlohmann::json::parse(metrics_json(hand_table()).dump());
  EXPECT_EQ(j["overall"]["tp"].get<int>(), 5);
  EXPECT_EQ(j["overall"]["n"].get<int>(), 14);
  EXPECT_NEAR(j["overall"]["precision"].get<double>(), 5.0 / 7.0, 1e-12);
  EXPECT_NEAR(j["overall"]["accuracy"].get<double>(), 10.0 / 14.0, 1e-12);

  const auto& pt = j["per_task"];
  ASSERT_EQ(pt.size(), 5u);
  EXPECT_NEAR(pt["pick"]["f1"].get<double>(), 2.0 / 3.0, 1e-12);
  EXPECT_EQ(pt["pick"]["fn"].get<int>(), 1);
  EXPECT_TRUE(pt["shake"]["precision"].is_null());
  EXPECT_TRUE(pt["shake"]["recall"].is_null());
  EXPECT_DOUBLE_EQ(pt["shake"]["accuracy"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(pt["wave"]["precision"].get<double>(), 0.0);  // 0 is not null
  EXPECT_TRUE(pt["wave"]["f1"].is_null());
  EXPECT_EQ(pt["empty"]["n"].get<int>(), 0);
  EXPECT_TRUE(pt["empty"]["accuracy"].is_null());

  const auto& m = j["macro"];
  EXPECT_TRUE(m["tp"].is_null());
  EXPECT_NEAR(m["precision"].get<double>(), 5.0 / 9.0, 1e-12);
  EXPECT_NEAR(m["recall"].get<double>(), 17.0 / 24.0, 1e-12);
  EXPECT_NEAR(m["f1"].get<double>(), 16.0 / 21.0, 1e-12);
  EXPECT_NEAR(m["accuracy"].get<double>(), 35.0 / 48.0, 1e-12);
  EXPECT_EQ(m["categories"]["precision"].get<int>(), 3);
  EXPECT_EQ(m["categories"]["total"].get<int>(), 5);
}

TEST(WriteMetricsReports, WritesThreeFilesThatMatchTheStrings) {
  const std::string dir = motif::test::temp_dir("metrics_report");
  const MetricsTable t = hand_table();
  write_metrics_reports(t, dir + "/eval_val");
  EXPECT_EQ(read_text_file(dir + "/eval_val.md"), metrics_markdown(t));
  EXPECT_EQ(read_text_file(dir + "/eval_val.csv"), metrics_csv(t));
  const auto j = nlohmann::json::parse(read_text_file(dir + "/eval_val.json"));
  EXPECT_NEAR(j["per_task"]["stir"]["recall"].get<double>(), 0.75, 1e-12);
  EXPECT_THROW(write_metrics_reports(t, dir + "/no/such/dir/x"), std::exception);
}

TEST(SummarizeSeeds, MeanAndSampleStdIgnoringUndefined) {
  const auto s = summarize_seeds({0.8, 0.9, std::nullopt, 1.0});
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->n, 3);
  EXPECT_NEAR(s->mean, 0.9, 1e-12);
  ASSERT_TRUE(s->std.has_value());
  EXPECT_NEAR(*s->std, 0.1, 1e-12);  // sqrt((0.01 + 0 + 0.01) / (3 - 1))
  EXPECT_EQ(format_summary(s), "0.900 ± 0.100");

  const auto one = summarize_seeds({std::nullopt, 0.8});
  ASSERT_TRUE(one.has_value());
  EXPECT_FALSE(one->std.has_value());
  EXPECT_EQ(format_summary(one), "0.800");
  EXPECT_FALSE(summarize_seeds({std::nullopt}).has_value());
  EXPECT_EQ(format_summary(std::nullopt), "—");
}

SeedResult seed(std::optional<double> vp, std::optional<double> vr, std::optional<double> tp,
                std::optional<double> tr) {
  SeedResult r;
  r.val.precision = vp;
  r.val.recall = vr;
  r.test.precision = tp;
  r.test.recall = tr;
  return r;
}

TEST(SweepMarkdown, RowsInOrderWithMeanStd) {
  std::vector<SweepCell> cells{
      {"human only", true, 0, {seed(0.7, 0.5, 0.6, 0.4)}},
      {"human + robot 20", true, 20,
       {seed(0.8, 0.6, std::nullopt, std::nullopt), seed(0.9, 0.6, 0.7, std::nullopt)}},
      {"robot 20", false, 20, {}},
  };
  const auto lines = lines_of(sweep_markdown(cells));
  ASSERT_EQ(lines.size(), 5u);
  EXPECT_EQ(lines[0],
            "| training data | val precision | val recall | test precision | test recall |");
  EXPECT_EQ(lines[2], "| human only | 0.700 | 0.500 | 0.600 | 0.400 |");
  // std of {0.8, 0.9} = sqrt(0.005) = 0.0707; of {0.6, 0.6} = 0.
  EXPECT_EQ(lines[3], "| human + robot 20 | 0.850 ± 0.071 | 0.600 ± 0.000 | 0.700 | — |");
  EXPECT_EQ(lines[4], "| robot 20 | — | — | — | — |");
}

TEST(RepresentationMarkdown, CanonicalOrderThenExtras) {
  std::vector<ResultRow> rows{{"flow", {seed(0.9, 0.8, 0.7, 0.6)}},
                              {"custom", {seed(0.1, 0.2, 0.3, 0.4)}},
                              {"raw", {seed(0.5, 0.5, 0.5, 0.5)}}};
  const auto lines = lines_of(representation_markdown(rows));
  ASSERT_EQ(lines.size(), 9u);
  EXPECT_EQ(lines[0].rfind("| representation |", 0), 0u);
  EXPECT_EQ(lines[2], "| raw | 0.500 | 0.500 | 0.500 | 0.500 |");
  EXPECT_EQ(lines[3], "| storyboard-2 | — | — | — | — |");
  EXPECT_EQ(lines[4].rfind("| storyboard-4 |", 0), 0u);
  EXPECT_EQ(lines[5].rfind("| storyboard-9 |", 0), 0u);
  EXPECT_EQ(lines[6], "| flow | 0.900 | 0.800 | 0.700 | 0.600 |");
  EXPECT_EQ(lines[7].rfind("| traj |", 0), 0u);
  EXPECT_EQ(lines[8], "| custom | 0.100 | 0.200 | 0.300 | 0.400 |");

  rows.push_back({"flow", {}});
  try {
    representation_markdown(rows);
    FAIL() << "expected motif::Error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("'flow' given twice"));
  }
}

TEST(Report, PredictionsCsvHasOneRowPerPairWithTheDecision) {
  std::vector<EvalRecord> records = {
      {"shake", 1, 0.75, "robot", "val", "robot-00003", "shake the bottle", "move up, then down", 1.0986},
      {"wave", 0, 0.5, "human", "val", "human-00001", "wave", "move \"left\"", 0.0},
  };
  const auto lines = lines_of(predictions_csv(records, DecisionRule::argmax()));
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], "demo,agent,category,task,motion,label,p1,logit_diff,decision");
  EXPECT_EQ(lines[1], "robot-00003,robot,shake,shake the bottle,\"move up, then down\",1,0.75,1.0986,1");
  EXPECT_EQ(lines[2], "human-00001,human,wave,wave,\"move \"\"left\"\"\",0,0.5,0,0");  // a tie is 0
  EXPECT_THAT(predictions_csv(records, DecisionRule::threshold(0.5)), HasSubstr(",0.5,0,1\n"));
}

TEST(Report, PrCurveJsonCarriesThePointsAndTheAveragePrecision) {
  const auto records = test::hand_records();
  const auto curve = precision_recall_curve(records);
  const auto j = pr_curve_json(curve);
  ASSERT_EQ(j.at("points").size(), curve.size());
  EXPECT_DOUBLE_EQ(j.at("average_precision").get<double>(), *average_precision(curve));
  EXPECT_DOUBLE_EQ(j.at("points")[0].at("threshold").get<double>(), curve[0].threshold);
  EXPECT_EQ(j.at("points")[0].at("tp").get<int64_t>(), curve[0].tp);
  EXPECT_TRUE(pr_curve_json({}).at("average_precision").is_null());
  EXPECT_TRUE(pr_curve_json({}).at("points").empty());
}

}  // namespace
}  // namespace motif::eval
